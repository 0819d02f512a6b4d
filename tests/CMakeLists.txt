find_package(GTest REQUIRED)
include(GoogleTest)

# Where the shared data (BAL files, Middlebury pairs) would be; tests that
# need it skip when it is absent.
set(CERES_ASKER_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data"
    CACHE PATH "Folder with bal/ and middlebury/ (optional)")

# ceres_asker_add_test(NAME source.cc... [LIBS lib...])
function(ceres_asker_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  list(GET ARG_UNPARSED_ARGUMENTS 0 _first)
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${_first})
    message(FATAL_ERROR "ceres_asker_add_test(${name}): ${_first} does not exist")
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ceres_asker::ceres_asker GTest::gmock GTest::gtest GTest::gtest_main ${ARG_LIBS})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    CERES_ASKER_SHARED_DATA_DIR="${CERES_ASKER_SHARED_DATA_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

ceres_asker_add_test(bounds_test bounds_test.cc)
ceres_asker_add_test(conjugate_gradients_test conjugate_gradients_test.cc)
ceres_asker_add_test(filter_test filter_test.cc)
ceres_asker_add_test(thread_pool_test thread_pool_test.cc)
ceres_asker_add_test(reduced_system_cholmod_test reduced_system_cholmod_test.cc
                     LIBS SuiteSparse::CHOLMOD)
ceres_asker_add_test(options_test options_test.cc)
if(CERES_ASKER_USE_SYSTEM_BLAS)
  ceres_asker_add_test(system_blas_test system_blas_test.cc
                       LIBS SuiteSparse::CHOLMOD ${CMAKE_DL_LIBS})
endif()
ceres_asker_add_test(damping_scaling_test damping_scaling_test.cc)
ceres_asker_add_test(smooth_truncated_loss_test smooth_truncated_loss_test.cc)
ceres_asker_add_test(vectorized_loss_function_test vectorized_loss_function_test.cc)
ceres_asker_add_test(cooperative_step_test cooperative_step_test.cc)
ceres_asker_add_test(restoration_test restoration_test.cc)
ceres_asker_add_test(robust_story_test robust_story_test.cc)
ceres_asker_add_test(invariants_test invariants_test.cc)
ceres_asker_add_test(graduation_end_test graduation_end_test.cc)
ceres_asker_add_test(baselines_test baselines_test.cc)
ceres_asker_add_test(drop_in_test drop_in_test.cc)
ceres_asker_add_test(mhq_test mhq_test.cc)
ceres_asker_add_test(initial_scales_test initial_scales_test.cc)
ceres_asker_add_test(weight_threshold_test weight_threshold_test.cc)

# Bundle adjustment pieces (examples/bal).
include(${CMAKE_CURRENT_SOURCE_DIR}/bal_tests.cmake OPTIONAL)
# The dense stereo example (examples/stereo).
include(${CMAKE_CURRENT_SOURCE_DIR}/stereo_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/colmap_tests.cmake OPTIONAL)
# Robust pose-graph SLAM (examples/pose_graph).
include(${CMAKE_CURRENT_SOURCE_DIR}/pose_graph_tests.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/least_squares_tests.cmake OPTIONAL)
# The benchmark plots' Python (scripts/plot_results.py).
include(${CMAKE_CURRENT_SOURCE_DIR}/python_tests.cmake OPTIONAL)
# Packaging: an install + find_package consumer project (cmake/).
include(${PROJECT_SOURCE_DIR}/cmake/ConsumerTest.cmake OPTIONAL)
ceres_asker_add_test(reliability_test reliability_test.cc)
ceres_asker_add_test(evaluation_callback_test evaluation_callback_test.cc)
if(CERES_ASKER_FUZZ)
  add_subdirectory(fuzz)
endif()
