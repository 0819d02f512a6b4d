#!/usr/bin/env bash
# Fuzzes the BAL reader (BalProblem::Load) with libFuzzer + ASan + UBSan:
#
#   bash scripts/fuzz.sh          # 60 seconds
#   bash scripts/fuzz.sh 300      # 5 minutes
#
#   1. installs the project's packages (scripts/install_deps.sh) and, if
#      missing, clang-14, libclang-rt-14-dev (libFuzzer, the sanitizer
#      runtimes) and libomp-14-dev (OpenMP for clang) with apt-get;
#   2. builds tests/fuzz/bal_reader_fuzzer in ./build-fuzz (clang-14,
#      RelWithDebInfo, CERES_ASKER_FUZZ=ON, CERES_ASKER_SANITIZE=address,undefined);
#   3. replays the seed corpus (tests/fuzz/corpus/) and the kept reproducers
#      (tests/fuzz/crashes/, if any) once: a known bug that comes back fails
#      here;
#   4. fuzzes a fresh copy of the seed corpus (build-fuzz/fuzz/corpus) for
#      SECONDS seconds (-max_total_time), with a dictionary of BAL / bzip2
#      tokens.
#
# Exits non-zero if the fuzzer found a crash, a sanitizer report, a leak, a
# contract violation (see bal_reader_fuzzer.cc), a hang (-timeout) or an
# out-of-memory (-rss_limit_mb); the input that did it is saved in
# build-fuzz/fuzz/artifacts/ and its name is printed. To reproduce:
#   build-fuzz/tests/fuzz/bal_reader_fuzzer build-fuzz/fuzz/artifacts/crash-...
#
# Time: the first build about 1-2 minutes on 2 cores (only the fuzzer and the
# one source file it tests are compiled), then SECONDS.
set -euo pipefail
cd "$(dirname "$0")/.."

seconds=${1:-60}
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "usage: bash scripts/fuzz.sh [SECONDS]   (a positive integer, default 60)" >&2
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
echo "== build bal_reader_fuzzer" >&2
cmake --build "$BUILD_DIR" --target bal_reader_fuzzer --parallel "$jobs"
build_end=$(date +%s)

fuzzer="$BUILD_DIR/tests/fuzz/bal_reader_fuzzer"
work="$BUILD_DIR/fuzz"
artifacts="$work/artifacts"
rm -rf "$work/corpus" "$artifacts"
mkdir -p "$work/corpus" "$artifacts"
cp tests/fuzz/corpus/* "$work/corpus/"

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

# ---- dictionary -----------------------------------------------------------------
dict="$work/bal.dict"
cat >"$dict" <<'EOF'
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

# ---- replay known inputs -----------------------------------------------------
replay=(tests/fuzz/corpus)
if [ -d tests/fuzz/crashes ] && [ -n "$(ls -A tests/fuzz/crashes 2>/dev/null)" ]; then
  replay+=(tests/fuzz/crashes)
fi
echo "== replay ${replay[*]}" >&2
"$fuzzer" -runs=0 -artifact_prefix="$artifacts/" "${replay[@]}" >"$work/replay.log" 2>&1 || {
  tail -n 60 "$work/replay.log" >&2
  echo "fuzz.sh: replaying the seed corpus / kept reproducers FAILED (log: $work/replay.log)" >&2
  exit 1
}

# ---- fuzz ---------------------------------------------------------------------------
echo "== fuzz for $seconds s (log: $work/fuzz.log)" >&2
set +e
"$fuzzer" "$work/corpus" \
  -max_total_time="$seconds" \
  -timeout=25 \
  -rss_limit_mb=2048 \
  -max_len=4096 \
  -dict="$dict" \
  -artifact_prefix="$artifacts/" \
  -print_final_stats=1 \
  >"$work/fuzz.log" 2>&1
rc=$?
set -e
end=$(date +%s)

grep -E '^Done [0-9]+ runs|stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added' \
  "$work/fuzz.log" >&2 || true
grep -E '^#[0-9]+' "$work/fuzz.log" | tail -n 1 >&2 || true
found=$(find "$artifacts" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' \
          -o -name 'oom-*' \) | sort)
echo "== fuzz.sh: build $(( build_end - start )) s, fuzzing $(( end - build_end )) s," \
     "corpus $(ls "$work/corpus" | wc -l) inputs" >&2
if [ "$rc" -ne 0 ] || [ -n "$found" ]; then
  grep -E -A40 'ERROR: (AddressSanitizer|LeakSanitizer|libFuzzer)|runtime error|CONTRACT VIOLATION' \
    "$work/fuzz.log" | head -n 80 >&2 || tail -n 60 "$work/fuzz.log" >&2
  echo "fuzz.sh: the fuzzer FAILED (exit status $rc). Inputs:" >&2
  for f in $found; do echo "  $f ($(stat -c %s "$f") bytes)" >&2; done
  echo "Reproduce: $fuzzer <input>   (full log: $work/fuzz.log)" >&2
  exit 1
fi
echo "fuzz.sh: no crash in $seconds s" >&2
