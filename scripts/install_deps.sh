#!/usr/bin/env bash
# Installs the Debian packages ceres_asker needs to build, test and plot
# (Debian 12 / Ubuntu 22.04 or later). Does nothing when all are present.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev libsuitesparse-dev
  # OpenBLAS for CHOLMOD's supernodal factorisation: Debian's Ceres pulls in
  # ATLAS, whose generic kernels took 85 % of an outlier-heavy pose graph's
  # solve; with OpenBLAS selected (update-alternatives does it on install)
  # the same solve takes about half the time (docs/POSE_GRAPH.md "The BLAS").
  # The pthread flavour is the thread-safe one; OPENBLAS_NUM_THREADS bounds it.
  libopenblas0-pthread
  libbz2-dev libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  python3 python3-matplotlib python3-numpy python3-pil python3-dev python3-venv
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

echo "Installing: ${missing[*]}"
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
