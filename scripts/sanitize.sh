#!/usr/bin/env bash
# Builds everything with AddressSanitizer + UndefinedBehaviorSanitizer
# (cmake/Sanitizers.cmake) in ./build-asan and runs the test suite there:
#
#   bash scripts/sanitize.sh            # build-asan, every test but packaging
#   BUILD_DIR=build-x bash scripts/sanitize.sh
#
# Any ASan report (out-of-bounds access, use after free, ...), UBSan report
# (signed overflow, misaligned or null access, bad shift, ...) or leak fails
# the test that hit it, and so this script.
#
# What is and is not checked:
#   * Our code (ceres_asker, examples/bal, the example runners, the tests) is
#     instrumented. Ceres, glog, gflags, SuiteSparse, libgomp and libstdc++
#     come from Debian and are not: memory errors inside them are invisible,
#     but every leak is still seen, because LeakSanitizer intercepts malloc
#     process-wide. No leak report comes from them today, so there is no
#     suppressions file; if one is ever needed, tests/lsan.supp is used
#     (only for leaks inside those libraries, never in our code).
#   * The packaging tests (ctest label `packaging`) are left out: they
#     install this build and build tests/consumer against it with the plain
#     compiler flags, and a consumer linked without -fsanitize cannot link an
#     instrumented static libceres_asker.a (undefined __asan_* / __ubsan_*
#     symbols). That says nothing about our code; scripts/test.sh runs them
#     on the normal build.
#   * The python.* tests run as usual (they do not load our binaries).
#   * After the tests, the examples run once each under the sanitizers:
#     robust_fit_demo, bundle_adjuster on a small synthetic scene with every
#     method, and on the smallest ../shared/data/bal file (if present) with
#     two threads.
#
# Time on 2 cores (Debian 12, GCC 12), from scratch: about 8 minutes
# (measured: build 446 s, tests 14 s, examples about 5 s), almost all of it
# compiling; the numbers are printed at the end.
set -euo pipefail
cd "$(dirname "$0")/.."

BUILD_DIR=${BUILD_DIR:-build-asan}
jobs=$(nproc)
start=$(date +%s)

bash scripts/install_deps.sh

echo "== configure $BUILD_DIR (RelWithDebInfo, address,undefined)" >&2
generator=()
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then
  generator=(-G Ninja)
fi
cmake -S . -B "$BUILD_DIR" "${generator[@]}" \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCERES_ASKER_SANITIZE=address,undefined \
  -DCERES_ASKER_BUILD_BENCHMARKS=OFF >/dev/null

echo "== build" >&2
build_start=$(date +%s)
# The tests' gtest_discover_tests step runs the instrumented binaries at build
# time; give it the same sanitizer settings as the test run.
export ASAN_OPTIONS=detect_leaks=1:detect_stack_use_after_return=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
# LeakSanitizer suppressions for leaks inside the uninstrumented system
# libraries (libgomp, libceres, glog), if any are ever needed: none are with
# Debian 12's packages (the whole suite runs leak-free), so the file does not
# exist. Never suppress a leak in our own code.
if [ -f tests/lsan.supp ]; then
  export LSAN_OPTIONS="suppressions=$PWD/tests/lsan.supp:print_suppressions=0"
fi
cmake --build "$BUILD_DIR" --parallel "$jobs"
build_end=$(date +%s)

echo "== ctest (sanitized, -LE packaging)" >&2
ctest --test-dir "$BUILD_DIR" --output-on-failure --timeout 900 -j "$jobs" -LE packaging
test_end=$(date +%s)

# The examples' own code paths (flags, runner, BAL reading of a real .bz2
# file, two threads) under the sanitizers too; a few seconds each.
echo "== examples (sanitized)" >&2
log="$BUILD_DIR/sanitize-examples.log"
: >"$log"
run_example() {
  echo "-- $*" >>"$log"
  if ! "$@" >>"$log" 2>&1; then
    tail -n 60 "$log" >&2
    echo "sanitize.sh: FAILED: $* (log: $log)" >&2
    exit 1
  fi
}
run_example "$BUILD_DIR/examples/robust_fit_demo"
run_example "$BUILD_DIR/examples/bundle_adjuster" --synthetic --synthetic_cameras=10 \
  --synthetic_points=500 --num_iterations=30 --methods=asker,irls,gnc,moo,ceres
bal=$(ls -S ../shared/data/bal/*/*.bz2 2>/dev/null | tail -n 1 || true)
if [ -n "$bal" ]; then
  run_example "$BUILD_DIR/examples/bundle_adjuster" --input="$bal" --num_iterations=5 \
    --methods=asker,moo --num_threads=2
else
  echo "   (no ../shared/data/bal/*/*.bz2: the real-data example is skipped)" >&2
fi
end=$(date +%s)

echo "== sanitize.sh: build $(( build_end - build_start )) s, tests $(( test_end - build_end )) s," \
     "examples $(( end - test_end )) s, total $(( end - start )) s" >&2
