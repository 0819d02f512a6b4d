#!/usr/bin/env bash
# Fuzzes the two file readers with libFuzzer + ASan + UBSan: the BAL reader
# (BalProblem::Load, tests/fuzz/bal_reader_fuzzer.cc) and the g2o reader
# (ParseG2o, tests/fuzz/g2o_reader_fuzzer.cc), one after the other, with
# SECONDS split between them (the BAL reader gets the odd second):
#
#   bash scripts/fuzz.sh          # 60 seconds: 30 BAL + 30 g2o
#   bash scripts/fuzz.sh 300      # 5 minutes: 150 + 150
#
#   1. installs the project's packages (scripts/install_deps.sh) and, if
#      missing, clang-14, libclang-rt-14-dev (libFuzzer, the sanitizer
#      runtimes) and libomp-14-dev (OpenMP for clang) with apt-get;
#   2. builds tests/fuzz/bal_reader_fuzzer and tests/fuzz/g2o_reader_fuzzer
#      in ./build-fuzz (clang-14, RelWithDebInfo, CERES_ASKER_FUZZ=ON,
#      CERES_ASKER_SANITIZE=address,undefined);
#   3. per fuzzer, replays its seed corpus (tests/fuzz/corpus/,
#      tests/fuzz/g2o_corpus/) and its kept reproducers (tests/fuzz/crashes/,
#      tests/fuzz/g2o_crashes/, if any) once: a known bug that comes back
#      fails here;
#   4. per fuzzer, fuzzes a fresh copy of its seed corpus
#      (build-fuzz/fuzz/<bal|g2o>/corpus) for its share of SECONDS
#      (-max_total_time), with a dictionary of its format's tokens.
#
# Exits non-zero if a fuzzer found a crash, a sanitizer report, a leak, a
# contract violation (see the two .cc files), a hang (-timeout) or an
# out-of-memory (-rss_limit_mb); the input that did it is saved in
# build-fuzz/fuzz/<bal|g2o>/artifacts/ and its name is printed. Both
# fuzzers run even when the first one fails. To reproduce:
#   build-fuzz/tests/fuzz/g2o_reader_fuzzer build-fuzz/fuzz/g2o/artifacts/crash-...
#
# Time: the first build about 1-2 minutes on 2 cores (only the fuzzers and
# the few source files they test are compiled), then SECONDS.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 2 ]; then
  echo "usage: bash scripts/fuzz.sh [SECONDS]   (an integer >= 2, default 60)" >&2
  exit 2
fi
BUILD_DIR=${BUILD_DIR:-build-fuzz}
jobs=$(nproc)
start=$(date +%s)

bash scripts/install_deps.sh

# ---- clang-14 with libFuzzer ------------------------------------------------
need=()
command -v clang-14 >/dev/null 2>&1 || need+=(clang-14)
command -v clang++-14 >/dev/null 2>&1 || need+=(clang-14)
# libomp-14-dev: the top-level CMakeLists.txt needs OpenMP, and clang's
# -fopenmp uses LLVM's libomp (the fuzzer itself does not link it).
for p in libclang-rt-14-dev libomp-14-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  mapfile -t need < <(printf '%s\n' "${need[@]}" | sort -u)
  echo "Installing: ${need[*]}" >&2
  sudo_cmd=()
  if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
  export DEBIAN_FRONTEND=noninteractive
  "${sudo_cmd[@]}" apt-get update -qq
  "${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

# ---- build --------------------------------------------------------------------
echo "== configure $BUILD_DIR (clang-14, fuzzers, address,undefined)" >&2
generator=()
if [ ! -f "$BUILD_DIR/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then
  generator=(-G Ninja)
fi
CC=clang-14 CXX=clang++-14 cmake -S . -B "$BUILD_DIR" "${generator[@]}" \
  -DCMAKE_CXX_COMPILER=clang++-14 \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCERES_ASKER_FUZZ=ON \
  -DCERES_ASKER_SANITIZE=address,undefined \
  -DCERES_ASKER_BUILD_BENCHMARKS=OFF >/dev/null
echo "== build bal_reader_fuzzer g2o_reader_fuzzer" >&2
cmake --build "$BUILD_DIR" --target bal_reader_fuzzer g2o_reader_fuzzer --parallel "$jobs"
build_end=$(date +%s)

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
mkdir -p "$BUILD_DIR/fuzz"

# ---- dictionaries -----------------------------------------------------------------
cat >"$BUILD_DIR/fuzz/bal.dict" <<'EOF'
# Tokens of the BAL text format and of bzip2 (scripts/fuzz.sh).
"BZh9"
"BZh1"
"1AY&SY"
"\x17rE8P\x90"
" "
"\x09"
"\x0a"
"\x0d\x0a"
"\x0b"
"\x0c"
"0"
"1"
"-1"
"+"
"-"
"+-1"
"."
"e"
"E"
"e+"
"e-"
"1e308"
"1e309"
"1e-320"
"-0"
"0x1p3"
"nan"
"inf"
"-inf"
"infinity"
"2147483647"
"2147483648"
"-2147483648"
"9223372036854775808"
"00000000000000000000000000000001"
"1 1 1\x0a"
"0 0 1 1\x0a"
EOF
cat >"$BUILD_DIR/fuzz/g2o.dict" <<'EOF'
# Tokens of the g2o text format (scripts/fuzz.sh).
"VERTEX_SE2"
"EDGE_SE2"
"VERTEX_SE3:QUAT"
"EDGE_SE3:QUAT"
"FIX"
"VERTEX_SE3"
" "
"\x09"
"\x0a"
"\x0d\x0a"
"\x0b"
"\x0c"
"0"
"1"
"-1"
"+"
"-"
"."
"e"
"e+"
"e-"
"1e308"
"1e309"
"1e-320"
"1e200"
"-1e200"
"-0"
"0x1p3"
"nan"
"inf"
"3.141592653589793"
"-3.141592653589793"
"2147483647"
"2147483648"
" 100 0 0 100 0 1000"
" 0 0 0 1"
" 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1"
"EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\x0a"
"VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\x0a"
EOF

# fuzz_one NAME SECONDS SEEDS KEPT: replays SEEDS (and KEPT if it holds
# files) once, then fuzzes a copy of SEEDS for SECONDS. Returns non-zero on
# any finding and says what and where.
fuzz_one() {
  local name=$1 secs=$2 seeds=$3 kept=$4
  local fuzzer="$BUILD_DIR/tests/fuzz/${name}_reader_fuzzer"
  local work="$BUILD_DIR/fuzz/$name"
  local artifacts="$work/artifacts"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$artifacts"
  cp "$seeds"/* "$work/corpus/"

  local replay=("$seeds")
  if [ -d "$kept" ] && [ -n "$(ls -A "$kept" 2>/dev/null)" ]; then replay+=("$kept"); fi
  echo "== $name: replay ${replay[*]}" >&2
  if ! "$fuzzer" -runs=0 -artifact_prefix="$artifacts/" "${replay[@]}" >"$work/replay.log" 2>&1; then
    tail -n 60 "$work/replay.log" >&2
    echo "fuzz.sh: $name: replaying the seed corpus / kept reproducers FAILED" \
         "(log: $work/replay.log)" >&2
    return 1
  fi

  echo "== $name: fuzz for $secs s (log: $work/fuzz.log)" >&2
  local rc t0 t1 found f
  t0=$(date +%s)
  set +e
  "$fuzzer" "$work/corpus" \
    -max_total_time="$secs" \
    -timeout=25 \
    -rss_limit_mb=2048 \
    -max_len=4096 \
    -dict="$BUILD_DIR/fuzz/$name.dict" \
    -artifact_prefix="$artifacts/" \
    -print_final_stats=1 \
    >"$work/fuzz.log" 2>&1
  rc=$?
  set -e
  t1=$(date +%s)

  grep -E '^Done [0-9]+ runs|stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added' \
    "$work/fuzz.log" >&2 || true
  grep -E '^#[0-9]+' "$work/fuzz.log" | tail -n 1 >&2 || true
  found=$(find "$artifacts" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
            -o -name 'oom-*' \) | sort)
  echo "== $name: fuzzing $(( t1 - t0 )) s, corpus $(ls "$work/corpus" | wc -l) inputs" >&2
  if [ "$rc" -ne 0 ] || [ -n "$found" ]; then
    grep -E -A40 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|CONTRACT VIOLATION' \
      "$work/fuzz.log" | head -n 80 >&2 || tail -n 60 "$work/fuzz.log" >&2
    echo "fuzz.sh: $name: the fuzzer FAILED (exit status $rc). Inputs:" >&2
    for f in $found; do echo "  $f ($(stat -c %s "$f") bytes)" >&2; done
    echo "Reproduce: $fuzzer <input>   (full log: $work/fuzz.log)" >&2
    return 1
  fi
  echo "fuzz.sh: $name: no crash in $secs s" >&2
}

# ---- fuzz -------------------------------------------------------------------------
g2o_seconds=$(( seconds / 2 ))
bal_seconds=$(( seconds - g2o_seconds ))
status=0
fuzz_one bal "$bal_seconds" tests/fuzz/corpus tests/fuzz/crashes || status=1
fuzz_one g2o "$g2o_seconds" tests/fuzz/g2o_corpus tests/fuzz/g2o_crashes || status=1
end=$(date +%s)
echo "== fuzz.sh: build $(( build_end - start )) s, fuzzing $(( end - build_end )) s" >&2
if [ "$status" -ne 0 ]; then
  echo "fuzz.sh: FAILED (see above)" >&2
  exit 1
fi
echo "fuzz.sh: no crash in $seconds s ($bal_seconds s BAL reader, $g2o_seconds s g2o reader)" >&2
