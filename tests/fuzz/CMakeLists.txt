# libFuzzer targets (scripts/fuzz.sh builds and runs them):
#
#   bal_reader_fuzzer   BalProblem::Load on arbitrary bytes (plain or bzip2),
#                       see bal_reader_fuzzer.cc for what it checks.
#   g2o_reader_fuzzer   ParseG2o (examples/pose_graph) on arbitrary bytes,
#                       see g2o_reader_fuzzer.cc for what it checks.
#
# Built only with CERES_ASKER_FUZZ=ON and Clang (libFuzzer is part of
# Clang's compiler-rt; Debian: clang-14 libclang-rt-14-dev):
#
#   CC=clang-14 CXX=clang++-14 cmake -S . -B build-fuzz -G Ninja \
#     -DCERES_ASKER_FUZZ=ON -DCERES_ASKER_SANITIZE=address,undefined
#   cmake --build build-fuzz --target bal_reader_fuzzer g2o_reader_fuzzer
#   build-fuzz/tests/fuzz/bal_reader_fuzzer -max_total_time=60 <corpus copy>
#
# Also registers the ctests `fuzz.bal_reader_corpus` and
# `fuzz.g2o_reader_corpus`, which replay each seed corpus (corpus/,
# g2o_corpus/) and every reproducer kept in crashes/ (g2o_crashes/) once
# (-runs=0 style, no fuzzing), so a fixed bug stays fixed.
option(CERES_ASKER_FUZZ "Build the libFuzzer targets (Clang only)" OFF)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "ceres_asker: CERES_ASKER_FUZZ=ON needs Clang (libFuzzer), the "
                  "compiler is ${CMAKE_CXX_COMPILER_ID}: no fuzz targets")
  return()
endif()

find_package(BZip2 REQUIRED)

# The reader's source is compiled into the fuzzer itself, so that libFuzzer's
# coverage instrumentation (-fsanitize=fuzzer) reaches it without changing
# how examples/bal is built. ASan/UBSan come from CERES_ASKER_SANITIZE.
add_executable(bal_reader_fuzzer
  bal_reader_fuzzer.cc
  ${PROJECT_SOURCE_DIR}/examples/bal/bal_problem.cc)
target_compile_features(bal_reader_fuzzer PRIVATE cxx_std_17)
target_include_directories(bal_reader_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(bal_reader_fuzzer PRIVATE Ceres::ceres BZip2::BZip2)
target_compile_options(bal_reader_fuzzer PRIVATE -fsanitize=fuzzer -g)
target_link_options(bal_reader_fuzzer PRIVATE -fsanitize=fuzzer)

set(_ceres_asker_fuzz_inputs "${CMAKE_CURRENT_SOURCE_DIR}/corpus")
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/crashes")
  list(APPEND _ceres_asker_fuzz_inputs "${CMAKE_CURRENT_SOURCE_DIR}/crashes")
endif()
# libFuzzer runs each file of the given directories once (-runs=0 means no
# fuzzing beyond the inputs) and exits non-zero on the first failure.
add_test(NAME fuzz.bal_reader_corpus
  COMMAND bal_reader_fuzzer -runs=0 ${_ceres_asker_fuzz_inputs})
set_tests_properties(fuzz.bal_reader_corpus PROPERTIES LABELS fuzz TIMEOUT 300)

# The g2o reader: its sources (and the group operations and the chaining it
# uses) compiled into the fuzzer, like the BAL reader's above.
add_executable(g2o_reader_fuzzer
  g2o_reader_fuzzer.cc
  ${PROJECT_SOURCE_DIR}/examples/pose_graph/g2o_io.cc
  ${PROJECT_SOURCE_DIR}/examples/pose_graph/pose_graph.cc
  ${PROJECT_SOURCE_DIR}/examples/pose_graph/chained_odometry.cc)
target_compile_features(g2o_reader_fuzzer PRIVATE cxx_std_17)
target_include_directories(g2o_reader_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(g2o_reader_fuzzer PRIVATE Ceres::ceres)
target_compile_options(g2o_reader_fuzzer PRIVATE -fsanitize=fuzzer -g)
target_link_options(g2o_reader_fuzzer PRIVATE -fsanitize=fuzzer)

set(_ceres_asker_g2o_fuzz_inputs "${CMAKE_CURRENT_SOURCE_DIR}/g2o_corpus")
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/g2o_crashes")
  list(APPEND _ceres_asker_g2o_fuzz_inputs "${CMAKE_CURRENT_SOURCE_DIR}/g2o_crashes")
endif()
add_test(NAME fuzz.g2o_reader_corpus
  COMMAND g2o_reader_fuzzer -runs=0 ${_ceres_asker_g2o_fuzz_inputs})
set_tests_properties(fuzz.g2o_reader_corpus PROPERTIES LABELS fuzz TIMEOUT 300)
