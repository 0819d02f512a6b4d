# Install rules, the CMake package (find_package(ceres_asker)), a build-tree
# export, a pkg-config file and the `docs` target.
#
# Included at the end of the top-level CMakeLists.txt, after the ceres_asker
# target exists. Everything here uses PROJECT_SOURCE_DIR / PROJECT_BINARY_DIR
# so that it also works when ceres_asker is add_subdirectory()'d.
#
# Install layout (relative to the prefix, GNUInstallDirs):
#   ${CMAKE_INSTALL_INCLUDEDIR}/ceres_asker/*.h      public headers only
#   ${CMAKE_INSTALL_LIBDIR}/libceres_asker.{a,so*}
#   ${CMAKE_INSTALL_LIBDIR}/cmake/ceres_asker/       CMake package
#   ${CMAKE_INSTALL_LIBDIR}/pkgconfig/ceres_asker.pc
#
# Components: ceres_asker_Runtime (the shared library, if any) and
# ceres_asker_Development (everything else).

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# The same option is declared in cmake/ConsumerTest.cmake, which is read
# earlier (from tests/); keep the two declarations identical.
option(CERES_ASKER_INSTALL "Generate the install rules of ceres_asker"
       ${CERES_ASKER_TOP_LEVEL})

# Where the CMake package goes (cmake/ConsumerTest.cmake checks this path).
set(CERES_ASKER_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/ceres_asker")

get_target_property(_ceres_asker_type ceres_asker TYPE)
if(_ceres_asker_type STREQUAL "STATIC_LIBRARY")
  set(CERES_ASKER_IS_STATIC ON)
else()
  set(CERES_ASKER_IS_STATIC OFF)
endif()

# The Ceres the consumer must find: the same major version, at least the
# minor version this library was built against.
if(DEFINED Ceres_VERSION_MAJOR AND DEFINED Ceres_VERSION_MINOR)
  set(CERES_ASKER_CERES_VERSION "${Ceres_VERSION_MAJOR}.${Ceres_VERSION_MINOR}")
else()
  set(CERES_ASKER_CERES_VERSION "")
endif()

if(CERES_ASKER_INSTALL)
  # ---- library and headers --------------------------------------------------
  install(TARGETS ceres_asker
    EXPORT ceres_askerTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT ceres_asker_Development
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT ceres_asker_Runtime
            NAMELINK_COMPONENT ceres_asker_Development
    RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT ceres_asker_Runtime
    INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

  # Public headers only: ceres_asker/*.h, not ceres_asker/internal/.
  install(DIRECTORY "${PROJECT_SOURCE_DIR}/ceres_asker/"
    DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/ceres_asker
    COMPONENT ceres_asker_Development
    FILES_MATCHING PATTERN "*.h"
    PATTERN "internal" EXCLUDE)

  # ---- CMake package: install tree ------------------------------------------
  install(EXPORT ceres_askerTargets
    NAMESPACE ceres_asker::
    DESTINATION ${CERES_ASKER_INSTALL_CMAKEDIR}
    COMPONENT ceres_asker_Development)

  write_basic_package_version_file(
    "${PROJECT_BINARY_DIR}/ceres_askerConfigVersion.cmake"
    VERSION ${PROJECT_VERSION}
    COMPATIBILITY SameMajorVersion)

  configure_package_config_file(
    "${PROJECT_SOURCE_DIR}/cmake/ceres_askerConfig.cmake.in"
    "${PROJECT_BINARY_DIR}/cmake/install/ceres_askerConfig.cmake"
    INSTALL_DESTINATION ${CERES_ASKER_INSTALL_CMAKEDIR})

  install(FILES
    "${PROJECT_BINARY_DIR}/cmake/install/ceres_askerConfig.cmake"
    "${PROJECT_BINARY_DIR}/ceres_askerConfigVersion.cmake"
    "${PROJECT_SOURCE_DIR}/cmake/SystemBlas.cmake"
    DESTINATION ${CERES_ASKER_INSTALL_CMAKEDIR}
    COMPONENT ceres_asker_Development)

  # ---- CMake package: build tree --------------------------------------------
  # find_package(ceres_asker) with ceres_asker_DIR=<this build dir> uses the
  # library and headers in place. The config file and the version file sit
  # next to ceres_askerTargets.cmake, as in the install tree.
  export(EXPORT ceres_askerTargets
    NAMESPACE ceres_asker::
    FILE "${PROJECT_BINARY_DIR}/ceres_askerTargets.cmake")

  configure_package_config_file(
    "${PROJECT_SOURCE_DIR}/cmake/ceres_askerConfig.cmake.in"
    "${PROJECT_BINARY_DIR}/ceres_askerConfig.cmake"
    INSTALL_DESTINATION "${PROJECT_BINARY_DIR}"
    INSTALL_PREFIX "${PROJECT_BINARY_DIR}")
  configure_file("${PROJECT_SOURCE_DIR}/cmake/SystemBlas.cmake"
                 "${PROJECT_BINARY_DIR}/SystemBlas.cmake" COPYONLY)

  # ---- pkg-config -----------------------------------------------------------
  # The prefix written into ceres_asker.pc is the one given at install time
  # (`cmake --install <build> --prefix <dir>`, or CMAKE_INSTALL_PREFIX), so the
  # file is correct wherever it is installed. The file is therefore configured
  # in two passes: now (everything but the prefix) and at install time.
  set(CERES_ASKER_PC_PREFIX "@CERES_ASKER_PC_INSTALL_PREFIX@")
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
    set(CERES_ASKER_PC_LIBDIR "${CMAKE_INSTALL_LIBDIR}")
  else()
    set(CERES_ASKER_PC_LIBDIR "\${prefix}/${CMAKE_INSTALL_LIBDIR}")
  endif()
  if(IS_ABSOLUTE "${CMAKE_INSTALL_INCLUDEDIR}")
    set(CERES_ASKER_PC_INCLUDEDIR "${CMAKE_INSTALL_INCLUDEDIR}")
  else()
    set(CERES_ASKER_PC_INCLUDEDIR "\${prefix}/${CMAKE_INSTALL_INCLUDEDIR}")
  endif()

  # Ceres (Debian's, at least) ships no ceres.pc, so it is linked with -lceres
  # directly. If libceres is not in a directory the linker searches by
  # default, add its directory.
  set(CERES_ASKER_PC_CERES_LIBS "-lceres")
  if(TARGET Ceres::ceres)
    foreach(_prop IMPORTED_LOCATION_RELEASE IMPORTED_LOCATION_RELWITHDEBINFO
                  IMPORTED_LOCATION_NOCONFIG IMPORTED_LOCATION
                  IMPORTED_LOCATION_DEBUG)
      get_target_property(_ceres_location Ceres::ceres ${_prop})
      if(_ceres_location)
        get_filename_component(_ceres_libdir "${_ceres_location}" DIRECTORY)
        list(FIND CMAKE_CXX_IMPLICIT_LINK_DIRECTORIES "${_ceres_libdir}" _idx)
        if(_idx EQUAL -1)
          set(CERES_ASKER_PC_CERES_LIBS "-L${_ceres_libdir} -lceres")
        endif()
        break()
      endif()
    endforeach()
  endif()

  # The static library needs OpenMP and CHOLMOD at the final link; the
  # shared one has them as private dependencies of its own.
  get_target_property(_cholmod_location SuiteSparse::CHOLMOD IMPORTED_LOCATION)
  if(_cholmod_location)
    get_filename_component(_cholmod_dir "${_cholmod_location}" DIRECTORY)
    set(CERES_ASKER_PC_CHOLMOD_LIBS "-L${_cholmod_dir} -lcholmod")
  else()
    set(CERES_ASKER_PC_CHOLMOD_LIBS "-lcholmod")
  endif()
  if(CERES_ASKER_IS_STATIC)
    set(CERES_ASKER_PC_LIBS "-L\${libdir} -lceres_asker ${CERES_ASKER_PC_CERES_LIBS} ${CERES_ASKER_PC_CHOLMOD_LIBS} ${OpenMP_CXX_FLAGS}")
    set(CERES_ASKER_PC_LIBS_PRIVATE "")
  else()
    set(CERES_ASKER_PC_LIBS "-L\${libdir} -lceres_asker ${CERES_ASKER_PC_CERES_LIBS}")
    set(CERES_ASKER_PC_LIBS_PRIVATE "${CERES_ASKER_PC_CHOLMOD_LIBS} ${OpenMP_CXX_FLAGS}")
  endif()
  string(STRIP "${CERES_ASKER_PC_LIBS}" CERES_ASKER_PC_LIBS)

  if(CERES_ASKER_PC_LIBS_PRIVATE STREQUAL "")
    set(CERES_ASKER_PC_LIBS_PRIVATE_LINE "")
  else()
    set(CERES_ASKER_PC_LIBS_PRIVATE_LINE "Libs.private: ${CERES_ASKER_PC_LIBS_PRIVATE}")
  endif()

  configure_file("${PROJECT_SOURCE_DIR}/cmake/ceres_asker.pc.in"
                 "${PROJECT_BINARY_DIR}/cmake/ceres_asker.pc.in" @ONLY)
  if(IS_ABSOLUTE "${CMAKE_INSTALL_LIBDIR}")
    set(_pc_destination "${CMAKE_INSTALL_LIBDIR}/pkgconfig")
  else()
    set(_pc_destination "\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/pkgconfig")
  endif()
  # One generated file per prefix, so that concurrent installs of this build
  # into different prefixes (the packaging tests do that) do not race.
  # file(INSTALL) is what install(FILES) runs: it honours DESTDIR and records
  # the file in install_manifest.txt.
  install(CODE "
    get_filename_component(CERES_ASKER_PC_INSTALL_PREFIX \"\${CMAKE_INSTALL_PREFIX}\" ABSOLUTE)
    string(MD5 _ceres_asker_pc_hash \"\${CERES_ASKER_PC_INSTALL_PREFIX}\")
    set(_ceres_asker_pc \"${PROJECT_BINARY_DIR}/cmake/install/pc-\${_ceres_asker_pc_hash}/ceres_asker.pc\")
    configure_file(\"${PROJECT_BINARY_DIR}/cmake/ceres_asker.pc.in\" \"\${_ceres_asker_pc}\" @ONLY)
    file(INSTALL DESTINATION \"${_pc_destination}\" TYPE FILE FILES \"\${_ceres_asker_pc}\")"
    COMPONENT ceres_asker_Development)
endif()

# ---- docs (Doxygen) -----------------------------------------------------------
# `cmake --build <build> --target docs` writes HTML to <build>/docs/html.
# Only for the top-level project, so that a parent's own `docs` target is not
# clobbered. Configuring never fails without Doxygen.
if(CERES_ASKER_TOP_LEVEL)
  find_package(Doxygen QUIET)
  if(DOXYGEN_FOUND)
    set(DOXYGEN_PROJECT_NAME "ceres_asker")
    set(DOXYGEN_PROJECT_NUMBER "${PROJECT_VERSION}")
    set(DOXYGEN_PROJECT_BRIEF "${PROJECT_DESCRIPTION}")
    set(DOXYGEN_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/docs")
    # The headers use plain // comments; list every declaration anyway.
    set(DOXYGEN_EXTRACT_ALL YES)
    set(DOXYGEN_EXTRACT_STATIC YES)
    set(DOXYGEN_FILE_PATTERNS "*.h")
    set(DOXYGEN_EXCLUDE "${PROJECT_SOURCE_DIR}/ceres_asker/internal")
    set(DOXYGEN_EXCLUDE_PATTERNS "*/internal/*")
    set(DOXYGEN_STRIP_FROM_PATH "${PROJECT_SOURCE_DIR}")
    set(DOXYGEN_STRIP_FROM_INC_PATH "${PROJECT_SOURCE_DIR}")
    set(DOXYGEN_FULL_PATH_NAMES YES)
    set(DOXYGEN_GENERATE_HTML YES)
    set(DOXYGEN_GENERATE_LATEX NO)
    set(DOXYGEN_WARN_IF_UNDOCUMENTED NO)
    set(DOXYGEN_QUIET YES)
    set(_ceres_asker_doc_inputs "${PROJECT_SOURCE_DIR}/ceres_asker")
    foreach(_md README.md CHANGELOG.md)
      if(EXISTS "${PROJECT_SOURCE_DIR}/${_md}")
        list(APPEND _ceres_asker_doc_inputs "${PROJECT_SOURCE_DIR}/${_md}")
      endif()
    endforeach()
    if(EXISTS "${PROJECT_SOURCE_DIR}/README.md")
      set(DOXYGEN_USE_MDFILE_AS_MAINPAGE "${PROJECT_SOURCE_DIR}/README.md")
    endif()
    doxygen_add_docs(docs ${_ceres_asker_doc_inputs}
      WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}"
      COMMENT "Generating the ceres_asker API documentation (${PROJECT_BINARY_DIR}/docs/html)")
  else()
    message(STATUS "ceres_asker: Doxygen not found, the `docs` target is unavailable")
  endif()
endif()
