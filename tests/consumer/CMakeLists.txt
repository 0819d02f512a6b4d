# A downstream project that uses an installed (or build-tree) ceres_asker the
# way a user would. Built and run by the packaging.* tests
# (cmake/ConsumerTest.cmake); it is not part of the main build.
cmake_minimum_required(VERSION 3.16)
project(ceres_asker_consumer LANGUAGES CXX)

find_package(ceres_asker 1 REQUIRED)
message(STATUS "ceres_asker ${ceres_asker_VERSION} from ${ceres_asker_DIR}")

add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE ceres_asker::ceres_asker)

enable_testing()
add_test(NAME consumer COMMAND consumer)
