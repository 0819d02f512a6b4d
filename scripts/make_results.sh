#!/usr/bin/env bash
# Regenerates every benchmark number, figure and table of docs/RESULTS.md:
#
#   1. builds the bundle_adjuster example (Release) in build/;
#   2. runs benchmarks/run_benchmarks.py into results/ (summary.csv started
#      afresh, traces/, ply/, logs/, manifest.json): the BAL instances
#      Ladybug-49, Trafalgar-21, Trafalgar-39 (skipped if ../shared/data/bal
#      is absent) and three synthetic scenes, x the methods asker,
#      asker_reference, irls, gnc2, gnc3, gnc5, moo, ceres, 100 iterations,
#      1 thread each;
#   3. runs scripts/plot_results.py: the PNGs into docs/img/ and the summary
#      table into docs/results_table.md.
#
#   bash scripts/make_results.sh                  # everything
#   bash scripts/make_results.sh --quick          # smoke run (see below)
#   bash scripts/make_results.sh --num_threads=2  # other run_benchmarks.py flags
#
# How long it takes (2 cores, runs one after another, 1 thread each): the
# 54 runs took 145 s at commit 2c1f73c (the BAL runs 2-5 s each, the
# synthetic scenes up to 6 s); plotting takes about 10 s. A build from
# scratch adds a few minutes. The run is sequential on purpose,
# so that the timings are not disturbed; keep the machine otherwise idle.
#
# --quick (10 iterations, only the smallest synthetic scene, no BAL) takes
# under a minute after the build, and writes into results/quick/ (figures in
# results/quick/img/, table in results/quick/results_table.md) so that it
# never overwrites docs/.
#
# Environment overrides: BUILD_DIR (build), RESULTS_DIR (results), IMG_DIR
# (docs/img), TABLE (docs/results_table.md), PYTHON (the first of python3,
# /usr/bin/python3 that imports matplotlib and numpy).
set -euo pipefail
cd "$(dirname "$0")/.."

quick=0
for arg in "$@"; do
  if [ "$arg" = "--quick" ]; then quick=1; fi
done
BUILD_DIR=${BUILD_DIR:-build}
if [ "$quick" = 1 ]; then
  RESULTS_DIR=${RESULTS_DIR:-results/quick}
  IMG_DIR=${IMG_DIR:-$RESULTS_DIR/img}
  TABLE=${TABLE:-$RESULTS_DIR/results_table.md}
else
  RESULTS_DIR=${RESULTS_DIR:-results}
  IMG_DIR=${IMG_DIR:-docs/img}
  TABLE=${TABLE:-docs/results_table.md}
fi

if [ -z "${PYTHON:-}" ]; then
  for candidate in python3 /usr/bin/python3; do
    if command -v "$candidate" >/dev/null 2>&1 &&
       "$candidate" -c "import matplotlib, numpy" >/dev/null 2>&1; then
      PYTHON=$candidate
      break
    fi
  done
fi
if [ -z "${PYTHON:-}" ]; then
  echo "make_results.sh: no python3 with matplotlib and numpy (Debian:" \
       "python3-matplotlib python3-numpy, see scripts/install_deps.sh); set PYTHON" >&2
  exit 1
fi

start=$(date +%s)
echo "== build ($BUILD_DIR, Release)" >&2
if [ -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
elif command -v ninja >/dev/null 2>&1; then
  cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
else
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$BUILD_DIR" --target bundle_adjuster --parallel "$(nproc)"

echo "== benchmarks -> $RESULTS_DIR" >&2
"$PYTHON" benchmarks/run_benchmarks.py --binary "$BUILD_DIR/examples/bundle_adjuster" \
  --out "$RESULTS_DIR" --fresh "$@"

echo "== figures -> $IMG_DIR, table -> $TABLE" >&2
"$PYTHON" scripts/plot_results.py --results "$RESULTS_DIR" --out "$IMG_DIR" \
  --markdown "$TABLE"

echo "== done in $(( $(date +%s) - start )) s" >&2
