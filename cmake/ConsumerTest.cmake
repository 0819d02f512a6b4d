# Packaging tests: a downstream project (tests/consumer/) is configured, built
# and run against ceres_asker the way users get it.
#
#   packaging.find_package_consumer  `cmake --install` this build into
#       <build>/tests/packaging/find_package/prefix, then
#       find_package(ceres_asker 1) with CMAKE_PREFIX_PATH=<that prefix>.
#   packaging.build_tree_consumer    find_package(ceres_asker 1) with
#       ceres_asker_DIR=<this build dir> (the build-tree export).
#   packaging.pkg_config_consumer    install as above, then compile and link
#       tests/consumer/main.cc with `pkg-config --cflags --libs ceres_asker`
#       (only if pkg-config is found).
#
# The library must be built before the tests run (ctest runs after the build).
# Each test starts from an empty work directory, so a stale install or cache
# cannot hide a broken export.
#
# This file has two roles:
#   * include()d from tests/CMakeLists.txt, it registers the tests;
#   * run by those tests as `cmake -DMODE=... -P cmake/ConsumerTest.cmake`,
#     it does the work of one test.

if(NOT CMAKE_SCRIPT_MODE_FILE)
  # ==== Registration (configure time) ==========================================

  # Declared identically in cmake/Install.cmake, which is read later.
  option(CERES_ASKER_INSTALL "Generate the install rules of ceres_asker"
         ${CERES_ASKER_TOP_LEVEL})

  if(NOT CERES_ASKER_INSTALL)
    message(STATUS "ceres_asker: CERES_ASKER_INSTALL is OFF, packaging tests not registered")
  else()
    get_property(_ceres_asker_multi_config GLOBAL PROPERTY GENERATOR_IS_MULTI_CONFIG)
    if(_ceres_asker_multi_config)
      set(_ceres_asker_multi_config ON)
    else()
      set(_ceres_asker_multi_config OFF)
    endif()
    # Lists cannot be passed through add_test() unchanged; join them with "|".
    string(REPLACE ";" "|" _ceres_asker_prefix_path "${CMAKE_PREFIX_PATH}")

    find_program(CERES_ASKER_PKG_CONFIG_EXECUTABLE NAMES pkg-config pkgconf)
    mark_as_advanced(CERES_ASKER_PKG_CONFIG_EXECUTABLE)

    set(_ceres_asker_modes find_package build_tree)
    if(CERES_ASKER_PKG_CONFIG_EXECUTABLE AND NOT WIN32)
      list(APPEND _ceres_asker_modes pkg_config)
    endif()

    foreach(_mode IN LISTS _ceres_asker_modes)
      set(_work_dir "${CMAKE_CURRENT_BINARY_DIR}/packaging/${_mode}")
      add_test(NAME packaging.${_mode}_consumer
        COMMAND "${CMAKE_COMMAND}"
          "-DMODE=${_mode}"
          "-DBUILD_DIR=${PROJECT_BINARY_DIR}"
          "-DCONSUMER_SOURCE_DIR=${PROJECT_SOURCE_DIR}/tests/consumer"
          "-DWORK_DIR=${_work_dir}"
          "-DCONFIG=$<CONFIG>"
          "-DMULTI_CONFIG=${_ceres_asker_multi_config}"
          "-DGENERATOR=${CMAKE_GENERATOR}"
          "-DGENERATOR_PLATFORM=${CMAKE_GENERATOR_PLATFORM}"
          "-DGENERATOR_TOOLSET=${CMAKE_GENERATOR_TOOLSET}"
          "-DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}"
          "-DCXX_COMPILER=${CMAKE_CXX_COMPILER}"
          "-DCTEST_COMMAND=${CMAKE_CTEST_COMMAND}"
          "-DCERES_DIR=${Ceres_DIR}"
          "-DPREFIX_PATH=${_ceres_asker_prefix_path}"
          "-DINSTALL_INCLUDEDIR=${CMAKE_INSTALL_INCLUDEDIR}"
          "-DINSTALL_LIBDIR=${CMAKE_INSTALL_LIBDIR}"
          "-DPKG_CONFIG=${CERES_ASKER_PKG_CONFIG_EXECUTABLE}"
          -P "${CMAKE_CURRENT_LIST_FILE}")
      set_tests_properties(packaging.${_mode}_consumer PROPERTIES
        LABELS packaging
        TIMEOUT 900)
    endforeach()
  endif()

else()
  # ==== One test (cmake -P) ====================================================
  cmake_minimum_required(VERSION 3.16)

  foreach(_var MODE BUILD_DIR CONSUMER_SOURCE_DIR WORK_DIR GENERATOR CXX_COMPILER
               CTEST_COMMAND INSTALL_INCLUDEDIR INSTALL_LIBDIR)
    if("${${_var}}" STREQUAL "")
      message(FATAL_ERROR "ConsumerTest.cmake: -D${_var}=... is required")
    endif()
  endforeach()

  # run(<what> <command>...): runs the command, fails the test if it fails.
  function(run what)
    message(STATUS "---- ${what}")
    execute_process(COMMAND ${ARGN} RESULT_VARIABLE _rc COMMAND_ECHO STDOUT)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR "FAILED: ${what} (exit status ${_rc})")
    endif()
  endfunction()

  set(_config_args "")
  if(MULTI_CONFIG AND NOT CONFIG STREQUAL "")
    set(_config_args --config "${CONFIG}")
  endif()

  file(REMOVE_RECURSE "${WORK_DIR}")
  file(MAKE_DIRECTORY "${WORK_DIR}")
  set(_prefix "${WORK_DIR}/prefix")

  # ---- install into a private prefix ----------------------------------------
  if(MODE STREQUAL "find_package" OR MODE STREQUAL "pkg_config")
    run("install ${BUILD_DIR} into ${_prefix}"
        "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${_prefix}" ${_config_args})

    foreach(_file
        "${INSTALL_INCLUDEDIR}/ceres_asker/ceres_asker.h"
        "${INSTALL_INCLUDEDIR}/ceres_asker/solve.h"
        "${INSTALL_LIBDIR}/cmake/ceres_asker/ceres_askerConfig.cmake"
        "${INSTALL_LIBDIR}/cmake/ceres_asker/ceres_askerConfigVersion.cmake"
        "${INSTALL_LIBDIR}/cmake/ceres_asker/ceres_askerTargets.cmake"
        "${INSTALL_LIBDIR}/pkgconfig/ceres_asker.pc")
      if(NOT EXISTS "${_prefix}/${_file}")
        message(FATAL_ERROR "FAILED: the install has no ${_file}")
      endif()
    endforeach()
    if(EXISTS "${_prefix}/${INSTALL_INCLUDEDIR}/ceres_asker/internal")
      message(FATAL_ERROR "FAILED: the private headers (ceres_asker/internal) were installed")
    endif()
  endif()

  if(MODE STREQUAL "find_package" OR MODE STREQUAL "build_tree")
    # ---- configure, build and run tests/consumer ----------------------------
    set(_consumer_build "${WORK_DIR}/build")
    set(_cmake_args
      -S "${CONSUMER_SOURCE_DIR}" -B "${_consumer_build}"
      -G "${GENERATOR}"
      "-DCMAKE_CXX_COMPILER=${CXX_COMPILER}"
      -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF
      -DCMAKE_FIND_USE_SYSTEM_PACKAGE_REGISTRY=OFF)
    if(NOT GENERATOR_PLATFORM STREQUAL "")
      list(APPEND _cmake_args -A "${GENERATOR_PLATFORM}")
    endif()
    if(NOT GENERATOR_TOOLSET STREQUAL "")
      list(APPEND _cmake_args -T "${GENERATOR_TOOLSET}")
    endif()
    if(NOT MAKE_PROGRAM STREQUAL "")
      list(APPEND _cmake_args "-DCMAKE_MAKE_PROGRAM=${MAKE_PROGRAM}")
    endif()
    if(NOT MULTI_CONFIG AND NOT CONFIG STREQUAL "")
      list(APPEND _cmake_args "-DCMAKE_BUILD_TYPE=${CONFIG}")
    endif()
    # Find Ceres where the library's own build found it.
    if(NOT CERES_DIR STREQUAL "" AND NOT CERES_DIR MATCHES "-NOTFOUND$")
      list(APPEND _cmake_args "-DCeres_DIR=${CERES_DIR}")
    endif()

    string(REPLACE "|" ";" _prefix_path "${PREFIX_PATH}")
    if(MODE STREQUAL "find_package")
      list(INSERT _prefix_path 0 "${_prefix}")
      set(_expected_dir_start "${_prefix}/")
    else()
      list(APPEND _cmake_args "-Dceres_asker_DIR=${BUILD_DIR}")
      set(_expected_dir_start "${BUILD_DIR}")
    endif()
    if(_prefix_path)
      # A list: pass it through an initial-cache file, not the command line.
      file(WRITE "${WORK_DIR}/initial_cache.cmake"
           "set(CMAKE_PREFIX_PATH [==[${_prefix_path}]==] CACHE STRING \"\")\n")
      list(APPEND _cmake_args -C "${WORK_DIR}/initial_cache.cmake")
    endif()

    run("configure the consumer" "${CMAKE_COMMAND}" ${_cmake_args})

    # The package must have come from where this test put it, not from some
    # other ceres_asker on the machine.
    file(STRINGS "${_consumer_build}/CMakeCache.txt" _dir_line
         REGEX "^ceres_asker_DIR:[A-Z]+=")
    string(REGEX REPLACE "^ceres_asker_DIR:[A-Z]+=" "" _found_dir "${_dir_line}")
    get_filename_component(_found_real "${_found_dir}" REALPATH)
    get_filename_component(_expected_real "${_expected_dir_start}" REALPATH)
    string(FIND "${_found_real}" "${_expected_real}" _pos)
    if(NOT _pos EQUAL 0)
      message(FATAL_ERROR "FAILED: ceres_asker was found in '${_found_dir}', "
                          "expected it under '${_expected_dir_start}'")
    endif()

    run("build the consumer" "${CMAKE_COMMAND}" --build "${_consumer_build}" ${_config_args})

    set(_ctest_config "")
    if(NOT CONFIG STREQUAL "")
      set(_ctest_config -C "${CONFIG}")
    endif()
    message(STATUS "---- run the consumer")
    execute_process(COMMAND "${CTEST_COMMAND}" ${_ctest_config} -V
                    WORKING_DIRECTORY "${_consumer_build}"
                    RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR "FAILED: the consumer did not run successfully")
    endif()

  elseif(MODE STREQUAL "pkg_config")
    # ---- compile and link main.cc with the flags of ceres_asker.pc ----------
    if(PKG_CONFIG STREQUAL "")
      message(FATAL_ERROR "ConsumerTest.cmake: -DPKG_CONFIG=... is required")
    endif()
    set(ENV{PKG_CONFIG_PATH} "${_prefix}/${INSTALL_LIBDIR}/pkgconfig")
    execute_process(COMMAND "${PKG_CONFIG}" --cflags --libs ceres_asker
                    RESULT_VARIABLE _rc OUTPUT_VARIABLE _flags
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR "FAILED: pkg-config --cflags --libs ceres_asker")
    endif()
    message(STATUS "pkg-config --cflags --libs ceres_asker: ${_flags}")
    string(FIND "${_flags}" "${_prefix}" _pos)
    if(_pos EQUAL -1)
      message(FATAL_ERROR "FAILED: the pkg-config flags do not point into ${_prefix}")
    endif()
    separate_arguments(_flags UNIX_COMMAND "${_flags}")
    set(_exe "${WORK_DIR}/consumer")
    run("compile and link the consumer with the pkg-config flags"
        "${CXX_COMPILER}" -std=c++17 -O2
        "${CONSUMER_SOURCE_DIR}/main.cc" -o "${_exe}" ${_flags})
    # A shared libceres_asker in a private prefix is not on the loader's path.
    foreach(_var LD_LIBRARY_PATH DYLD_LIBRARY_PATH)
      if("$ENV{${_var}}" STREQUAL "")
        set(ENV{${_var}} "${_prefix}/${INSTALL_LIBDIR}")
      else()
        set(ENV{${_var}} "${_prefix}/${INSTALL_LIBDIR}:$ENV{${_var}}")
      endif()
    endforeach()
    run("run the consumer" "${_exe}")

  else()
    message(FATAL_ERROR "ConsumerTest.cmake: unknown MODE '${MODE}'")
  endif()

  message(STATUS "---- packaging test '${MODE}' passed")
endif()
