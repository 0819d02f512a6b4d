cmake_minimum_required(VERSION 3.16)

# The version lives in ceres_asker/version.h; read it from there.
file(READ "${CMAKE_CURRENT_SOURCE_DIR}/ceres_asker/version.h" _version_h)
foreach(_part MAJOR MINOR PATCH)
  string(REGEX MATCH "CERES_ASKER_VERSION_${_part} ([0-9]+)" _ "${_version_h}")
  set(_version_${_part} "${CMAKE_MATCH_1}")
endforeach()

project(ceres_asker
  VERSION ${_version_MAJOR}.${_version_MINOR}.${_version_PATCH}
  DESCRIPTION "ASKER, the graduated filter method for robust estimation, on Ceres"
  LANGUAGES CXX)

if(CMAKE_PROJECT_NAME STREQUAL PROJECT_NAME)
  set(CERES_ASKER_TOP_LEVEL ON)
else()
  set(CERES_ASKER_TOP_LEVEL OFF)
endif()

option(CERES_ASKER_BUILD_TESTS "Build the tests" ${CERES_ASKER_TOP_LEVEL})
option(CERES_ASKER_BUILD_EXAMPLES "Build the examples" ${CERES_ASKER_TOP_LEVEL})
option(CERES_ASKER_BUILD_BENCHMARKS "Build the benchmarks" ${CERES_ASKER_TOP_LEVEL})
# The Python module ceres_asker._core (python/); pyproject.toml turns it on.
option(CERES_ASKER_BUILD_PYTHON "Build the Python module (pip install .)" OFF)

if(CERES_ASKER_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Ceres 2.1 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
include(cmake/Sanitizers.cmake)
option(CERES_ASKER_USE_SYSTEM_BLAS
  "Link the generic libblas.so.3 (the system's selected BLAS), not ATLAS' own libraries that Debian's Ceres target names"
  ON)
if(CERES_ASKER_USE_SYSTEM_BLAS)
  include(cmake/SystemBlas.cmake)
  ceres_asker_use_system_blas()
endif()

add_library(ceres_asker
  ceres_asker/internal/asker_minimizer.cc
  ceres_asker/internal/baseline_minimizers.cc
  ceres_asker/internal/conjugate_gradients.cc
  ceres_asker/internal/drop_in.cc
  ceres_asker/internal/filter.cc
  ceres_asker/internal/half_quadratic.cc
  ceres_asker/internal/kernel_batch.cc
  ceres_asker/internal/kernel_convexity.cc
  ceres_asker/internal/weight_threshold.cc
  ceres_asker/internal/linear_model_solver.cc
  ceres_asker/internal/mhq_minimizer.cc
  ceres_asker/internal/minimizer.cc
  ceres_asker/internal/normal_equations_implicit_product.cc
  ceres_asker/internal/normal_equations_solver.cc
  ceres_asker/internal/normal_equations_structure.cc
  ceres_asker/internal/normal_equations_subset.cc
  ceres_asker/internal/options.cc
  ceres_asker/internal/preconditioner_check.cc
  ceres_asker/internal/problem_data.cc
  ceres_asker/internal/reduced_system_cholmod.cc
  ceres_asker/internal/reduced_system_conjugate_gradients.cc
  ceres_asker/internal/reduced_system_solver.cc
  ceres_asker/internal/restoration.cc
  ceres_asker/internal/smooth_truncated_loss.cc
  ceres_asker/internal/solve.cc
  ceres_asker/internal/step_solver.cc
  ceres_asker/internal/step_solver_native.cc
  ceres_asker/internal/step_solver_shadow.cc
  ceres_asker/internal/summary.cc
  ceres_asker/internal/thread_pool.cc
  ceres_asker/internal/version.cc)
add_library(ceres_asker::ceres_asker ALIAS ceres_asker)
target_compile_features(ceres_asker PUBLIC cxx_std_17)
target_include_directories(ceres_asker PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# CHOLMOD factors the native step solver's reduced system. It is the
# SuiteSparse Ceres itself is built with; Ceres' package defines the target.
if(NOT TARGET SuiteSparse::CHOLMOD)
  find_package(SuiteSparse COMPONENTS CHOLMOD)
endif()
if(NOT TARGET SuiteSparse::CHOLMOD)
  message(FATAL_ERROR "CHOLMOD (SuiteSparse) was not found: install libsuitesparse-dev")
endif()
target_link_libraries(ceres_asker PUBLIC Ceres::ceres
  PRIVATE OpenMP::OpenMP_CXX SuiteSparse::CHOLMOD)
set_target_properties(ceres_asker PROPERTIES
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}
  POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(ceres_asker PRIVATE -Wall -Wextra -Wno-unused-parameter)
endif()

if(CERES_ASKER_BUILD_EXAMPLES OR CERES_ASKER_BUILD_TESTS OR CERES_ASKER_BUILD_BENCHMARKS)
  add_subdirectory(examples)
endif()

if(CERES_ASKER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(CERES_ASKER_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

if(CERES_ASKER_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- install / export (cmake/) ---------------------------------------------
include(cmake/Install.cmake)
