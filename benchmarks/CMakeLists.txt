# Needs no Google Benchmark: it alternates the two solvers itself.
add_executable(curve_fit_benchmark curve_fit_benchmark.cc)
target_link_libraries(curve_fit_benchmark PRIVATE ceres_asker::ceres_asker)
target_include_directories(curve_fit_benchmark PRIVATE ${PROJECT_SOURCE_DIR})

find_package(benchmark QUIET)
if(NOT benchmark_FOUND)
  message(STATUS "ceres_asker: Google Benchmark not found, benchmarks are not built "
                 "(Debian: apt-get install libbenchmark-dev)")
  return()
endif()

add_executable(iteration_cost_benchmark iteration_cost_benchmark.cc)
target_link_libraries(iteration_cost_benchmark PRIVATE
  ceres_asker::ceres_asker ceres_asker_bal benchmark::benchmark)
target_include_directories(iteration_cost_benchmark PRIVATE ${PROJECT_SOURCE_DIR})

find_package(BZip2 REQUIRED)  # io_benchmark writes a .bz2 input
add_executable(io_benchmark io_benchmark.cc)
target_link_libraries(io_benchmark PRIVATE
  ceres_asker_bal ceres_asker_colmap BZip2::BZip2 benchmark::benchmark)
target_include_directories(io_benchmark PRIVATE ${PROJECT_SOURCE_DIR})
