# Lets the BLAS the system selects at run time do CHOLMOD's dense work.
#
# Debian's Ceres package was configured with ATLAS, and its exported target
# names ATLAS' own libraries (libf77blas.so, libatlas.so) next to the generic
# libblas.so and liblapack.so. A program linked against that list loads
# ATLAS' libf77blas directly, and its dgemm_/dsyrk_ shadow those of the
# libblas.so.3 that `update-alternatives` points at: OpenBLAS installed and
# selected, CHOLMOD's supernodal factorisation still ran in ATLAS' generic
# kernels (measured: 85 % of an outlier-heavy pose graph's solve; the same
# solve in 0.52x the time once OpenBLAS is the one loaded, docs/POSE_GRAPH.md
# "The BLAS").
#
# ceres_asker_use_system_blas() removes the ATLAS-only entries from the link
# interfaces of the imported targets that carry them (Ceres::ceres, and
# BLAS::BLAS, which Ceres' FindSuiteSparse hangs on every SuiteSparse target)
# and names the generic libblas.so in their place, so nothing BLAS provides
# is lost: libblas.so.3 is ATLAS itself when ATLAS is the selected
# alternative. Ceres' own code uses only LAPACK, through liblapack.so.3.
# Without a generic libblas.so, or without ATLAS in the lists, nothing
# changes.
function(ceres_asker_use_system_blas)
  find_library(CERES_ASKER_GENERIC_BLAS NAMES blas)
  mark_as_advanced(CERES_ASKER_GENERIC_BLAS)
  if(NOT CERES_ASKER_GENERIC_BLAS)
    return()
  endif()
  set(all_dropped "")
  foreach(target IN ITEMS Ceres::ceres BLAS::BLAS)
    if(NOT TARGET ${target})
      continue()
    endif()
    get_target_property(libs ${target} INTERFACE_LINK_LIBRARIES)
    if(NOT libs)
      continue()
    endif()
    set(kept "")
    set(dropped "")
    set(has_generic FALSE)
    foreach(lib IN LISTS libs)
      if(lib MATCHES "(^|/)lib(f77blas|atlas)\\.so$")
        list(APPEND dropped "${lib}")
      else()
        list(APPEND kept "${lib}")
        if(lib MATCHES "(^|/)libblas\\.so$")
          set(has_generic TRUE)
        endif()
      endif()
    endforeach()
    if(dropped)
      if(NOT has_generic)
        list(APPEND kept "${CERES_ASKER_GENERIC_BLAS}")
      endif()
      set_property(TARGET ${target} PROPERTY INTERFACE_LINK_LIBRARIES "${kept}")
      list(APPEND all_dropped ${dropped})
    endif()
  endforeach()
  if(all_dropped)
    list(REMOVE_DUPLICATES all_dropped)
    message(STATUS "ceres_asker: BLAS through ${CERES_ASKER_GENERIC_BLAS} "
                   "(the selected alternative), not ${all_dropped}")
  endif()
endfunction()
