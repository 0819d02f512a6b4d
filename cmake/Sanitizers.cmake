# Builds everything in this project with compiler sanitizers.
#
#   cmake -S . -B build-asan -DCERES_ASKER_SANITIZE=address,undefined
#
# CERES_ASKER_SANITIZE is a comma (or semicolon) separated list of
# -fsanitize= values: address, undefined, leak, thread, memory (clang only),
# ... Empty (the default) changes nothing. When it is set, every target of
# this project (the library, examples, tests, benchmarks, fuzzers) is compiled
# and linked with
#
#   -fsanitize=<list> -fno-omit-frame-pointer
#   -fno-sanitize-recover=undefined        (when "undefined" is in the list)
#
# so that a UBSan finding ends the test that hit it instead of scrolling by.
#
# Included from the top-level CMakeLists.txt before any target is created, so
# the directory-level options below reach every target in every
# subdirectory. Projects outside this build (the packaging tests' consumer,
# tests/consumer) are not instrumented; neither are the system libraries
# (Ceres, glog, libgomp, libstdc++), so errors inside them are not seen and
# they can produce false-positive leak reports (see tests/lsan.supp and
# scripts/sanitize.sh).

set(CERES_ASKER_SANITIZE "" CACHE STRING
    "Sanitizers for every target, e.g. 'address,undefined' (empty: none)")

if(NOT CERES_ASKER_SANITIZE STREQUAL "")
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    message(FATAL_ERROR "CERES_ASKER_SANITIZE=${CERES_ASKER_SANITIZE}: sanitizers "
                        "need GCC or Clang, the compiler is ${CMAKE_CXX_COMPILER_ID}")
  endif()

  string(REPLACE ";" "," _ceres_asker_sanitize "${CERES_ASKER_SANITIZE}")
  string(REPLACE " " "" _ceres_asker_sanitize "${_ceres_asker_sanitize}")
  string(REPLACE "," ";" _ceres_asker_sanitize_list "${_ceres_asker_sanitize}")
  list(REMOVE_ITEM _ceres_asker_sanitize_list "")
  list(REMOVE_DUPLICATES _ceres_asker_sanitize_list)
  if(("address" IN_LIST _ceres_asker_sanitize_list OR "leak" IN_LIST _ceres_asker_sanitize_list)
     AND ("thread" IN_LIST _ceres_asker_sanitize_list OR "memory" IN_LIST _ceres_asker_sanitize_list))
    message(FATAL_ERROR "CERES_ASKER_SANITIZE=${CERES_ASKER_SANITIZE}: address/leak "
                        "cannot be combined with thread or memory; use separate builds")
  endif()
  list(JOIN _ceres_asker_sanitize_list "," _ceres_asker_sanitize)

  set(_ceres_asker_sanitize_flags
      "-fsanitize=${_ceres_asker_sanitize}" -fno-omit-frame-pointer)
  if("undefined" IN_LIST _ceres_asker_sanitize_list)
    list(APPEND _ceres_asker_sanitize_flags -fno-sanitize-recover=undefined)
  endif()

  # Fail at configure time, with the reason, rather than at the first link:
  # e.g. clang without libclang-rt-NN-dev, or GCC without libasan/libubsan.
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS "")
  set(CMAKE_REQUIRED_QUIET ON)
  set(_ceres_asker_saved_required_link_options "${CMAKE_REQUIRED_LINK_OPTIONS}")
  list(JOIN _ceres_asker_sanitize_flags " " CMAKE_REQUIRED_FLAGS)
  set(CMAKE_REQUIRED_LINK_OPTIONS ${_ceres_asker_sanitize_flags})
  unset(CERES_ASKER_SANITIZE_WORKS CACHE)
  check_cxx_source_compiles("int main() { return 0; }" CERES_ASKER_SANITIZE_WORKS)
  set(CMAKE_REQUIRED_FLAGS "")
  set(CMAKE_REQUIRED_LINK_OPTIONS "${_ceres_asker_saved_required_link_options}")
  if(NOT CERES_ASKER_SANITIZE_WORKS)
    message(FATAL_ERROR "CERES_ASKER_SANITIZE=${CERES_ASKER_SANITIZE}: ${CMAKE_CXX_COMPILER} "
                        "cannot compile and link with ${_ceres_asker_sanitize_flags} "
                        "(Debian: libasan8/libubsan1 for GCC 12, libclang-rt-14-dev for clang-14)")
  endif()

  message(STATUS "ceres_asker: sanitizers on every target: ${_ceres_asker_sanitize_flags}")
  add_compile_options(${_ceres_asker_sanitize_flags})
  add_link_options(${_ceres_asker_sanitize_flags})
endif()
