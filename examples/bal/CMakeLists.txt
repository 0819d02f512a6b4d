# Bundle adjustment support: BAL file I/O, camera models with analytic
# Jacobians, synthetic scenes (a ring, a city).
find_package(BZip2 REQUIRED)

add_library(ceres_asker_bal STATIC
  bal_problem.cc
  bal_statistics.cc
  camera_models.cc
  city_scene.cc
  synthetic_scene.cc)
target_compile_features(ceres_asker_bal PUBLIC cxx_std_17)
target_include_directories(ceres_asker_bal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ceres_asker_bal PUBLIC Ceres::ceres PRIVATE BZip2::BZip2)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(ceres_asker_bal PRIVATE -Wall -Wextra -Wno-unused-parameter)
endif()
