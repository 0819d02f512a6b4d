# ceres_asker._core, the pybind11 module behind the Python package
# (python/ceres_asker). Built by `pip install .` (pyproject.toml sets
# CERES_ASKER_BUILD_PYTHON=ON); the library target ceres_asker is linked in,
# and so are the example libraries the problem families wrap (BAL and the BA
# runner, COLMAP models, pose graphs).
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# The example libraries come from examples/CMakeLists.txt, the one list of
# their sources. When the examples are not part of this build (pip turns
# them off), that directory is added EXCLUDE_FROM_ALL: only the libraries
# _core links are compiled, none of the example programs.
if(NOT TARGET ceres_asker_ba_runner)
  add_subdirectory(${PROJECT_SOURCE_DIR}/examples
                   ${PROJECT_BINARY_DIR}/examples EXCLUDE_FROM_ALL)
endif()
set(_example_libraries
  ceres_asker_bal ceres_asker_ba_runner ceres_asker_colmap ceres_asker_pose_graph)
# They are static and linked into a shared module.
set_target_properties(${_example_libraries} PROPERTIES POSITION_INDEPENDENT_CODE ON)

pybind11_add_module(_core MODULE
  src/core.cc
  src/least_squares.cc
  src/interrupt.cc
  src/results.cc
  src/bal.cc
  src/colmap.cc
  src/pose_graph.cc)
target_link_libraries(_core PRIVATE ceres_asker::ceres_asker ${_example_libraries})
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_core PRIVATE -Wall -Wextra -Wno-unused-parameter)
endif()

# scikit-build-core installs into the wheel's root; the package is ceres_asker/.
install(TARGETS _core LIBRARY DESTINATION ceres_asker)
