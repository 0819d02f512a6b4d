#!/usr/bin/env bash
# Quick start, part 1: installs what is missing, builds, and runs the demos:
# a robust line fit and robust bundle adjustment of a generated scene with
# 30 % gross outliers, ASKER against IRLS and plain ceres::Solve.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install_deps.sh
bash scripts/build.sh
./build/examples/robust_fit_demo
./build/examples/bundle_adjuster --synthetic --methods=asker,irls,ceres \
  | sed -n '/^Side by side/,$p'
