# Tests of the Python result scripts (scripts/plot_results.py,
# scripts/plot_stereo.py), run by ctest:
#
#   python.performance_profile   tests/python/test_performance_profile.py
#   python.plot_results_smoke    tests/python/test_plot_results.py
#   python.plot_stereo           tests/python/test_plot_stereo.py
#
# Included from tests/CMakeLists.txt. They need a Python 3 interpreter that
# can import matplotlib, numpy and Pillow (Debian: python3-matplotlib,
# python3-numpy, python3-pil),
# not the C++ binaries or ../shared, and take a few seconds. The interpreter
# is CERES_ASKER_PYTHON if set, else the one find_package(Python3) finds, else
# /usr/bin/python3 (a python3 earlier on PATH, e.g. pyenv's, may lack the
# Debian packages). Without a suitable interpreter the tests are skipped with
# a message.

set(CERES_ASKER_PYTHON "" CACHE FILEPATH
    "Python 3 with matplotlib and numpy for the python.* tests (empty: search)")

set(_ceres_asker_python_candidates)
if(CERES_ASKER_PYTHON)
  list(APPEND _ceres_asker_python_candidates "${CERES_ASKER_PYTHON}")
else()
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_Interpreter_FOUND)
    list(APPEND _ceres_asker_python_candidates "${Python3_EXECUTABLE}")
  endif()
  foreach(_candidate /usr/bin/python3 /usr/local/bin/python3)
    if(EXISTS "${_candidate}")
      list(APPEND _ceres_asker_python_candidates "${_candidate}")
    endif()
  endforeach()
  list(REMOVE_DUPLICATES _ceres_asker_python_candidates)
endif()

set(_ceres_asker_python "")
foreach(_candidate IN LISTS _ceres_asker_python_candidates)
  execute_process(
    COMMAND "${_candidate}" -c "import matplotlib, numpy, PIL"
    RESULT_VARIABLE _ceres_asker_python_result
    OUTPUT_QUIET ERROR_QUIET
    TIMEOUT 60)
  if(_ceres_asker_python_result EQUAL 0)
    set(_ceres_asker_python "${_candidate}")
    break()
  endif()
endforeach()

if(NOT _ceres_asker_python)
  if(_ceres_asker_python_candidates)
    string(REPLACE ";" ", " _tried "${_ceres_asker_python_candidates}")
    message(STATUS "ceres_asker: python.* tests skipped: no Python 3 with matplotlib "
                   "and numpy (tried ${_tried}); set CERES_ASKER_PYTHON")
  else()
    message(STATUS "ceres_asker: python.* tests skipped: no Python 3 interpreter found")
  endif()
else()
  message(STATUS "ceres_asker: python.* tests use ${_ceres_asker_python}")
  set(_ceres_asker_python_env
    "MPLBACKEND=Agg"
    "CERES_ASKER_SCRIPTS_DIR=${CMAKE_CURRENT_LIST_DIR}/../scripts"
    "PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME python.performance_profile
    COMMAND "${_ceres_asker_python}"
            "${CMAKE_CURRENT_LIST_DIR}/python/test_performance_profile.py")
  add_test(NAME python.plot_results_smoke
    COMMAND "${_ceres_asker_python}"
            "${CMAKE_CURRENT_LIST_DIR}/python/test_plot_results.py")
  add_test(NAME python.plot_stereo
    COMMAND "${_ceres_asker_python}"
            "${CMAKE_CURRENT_LIST_DIR}/python/test_plot_stereo.py")
  set_tests_properties(python.performance_profile python.plot_results_smoke
                       python.plot_stereo
    PROPERTIES ENVIRONMENT "${_ceres_asker_python_env}" TIMEOUT 120 LABELS python)
endif()
