# Dense stereo correspondence (Le & Zach 2020, section 6.2): PNG I/O, census
# matching cost, the eq. 16 problem, and the stereo_demo driver.
find_package(PNG)
if(NOT PNG_FOUND)
  message(STATUS "libpng not found: skipping the stereo example (ceres_asker_stereo, stereo_demo)")
  return()
endif()

add_library(ceres_asker_stereo STATIC
  png_io.cc
  stereo_problem.cc)
target_compile_features(ceres_asker_stereo PUBLIC cxx_std_17)
target_include_directories(ceres_asker_stereo PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ceres_asker_stereo PUBLIC ceres_asker::ceres_asker PNG::PNG)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(ceres_asker_stereo PRIVATE -Wall -Wextra -Wno-unused-parameter)
endif()

find_package(gflags REQUIRED)
add_executable(stereo_demo stereo_demo.cc)
target_link_libraries(stereo_demo PRIVATE ceres_asker_stereo gflags)
if(TARGET glog::glog)
  target_link_libraries(stereo_demo PRIVATE glog::glog)
endif()
