# A downstream project that uses an installed (or build-tree) ceres_asker the
# way a user would. Built and run by the packaging.* tests
# (cmake/ConsumerTest.cmake); it is not part of the main build.
cmake_minimum_required(VERSION 3.16)
project(ceres_asker_consumer LANGUAGES CXX)

find_package(ceres_asker 1 REQUIRED)
message(STATUS "ceres_asker ${ceres_asker_VERSION} from ${ceres_asker_DIR}")
# The package hands the consumer the system's BLAS (SystemBlas.cmake):
# ATLAS' own libraries are no longer in Ceres' link interface.
get_target_property(_ceres_libs Ceres::ceres INTERFACE_LINK_LIBRARIES)
if(_ceres_libs MATCHES "libf77blas\\.so|libatlas\\.so")
  message(FATAL_ERROR "Ceres::ceres still links ATLAS directly: ${_ceres_libs}")
endif()

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE ceres_asker::ceres_asker)

enable_testing()
add_test(NAME consumer COMMAND consumer)
