# CHOLMOD (SuiteSparse) is optional: when found, the modes solver may use it through Eigen's
# CholmodSupport; without it the core falls back to Eigen's SimplicialLDLT.
# Debian's libsuitesparse-dev 5.x ships no CMake package, so look for the library directly.
option(FORCEHET_CHOLMOD "Use CHOLMOD for sparse factorisations when it is installed" ON)
if(FORCEHET_CHOLMOD)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(CHOLMOD_LIBRARY cholmod)
  if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY)
    message(STATUS "forcehet: CHOLMOD found (${CHOLMOD_LIBRARY})")
    target_include_directories(forcehet_core PUBLIC ${CHOLMOD_INCLUDE_DIR})
    target_link_libraries(forcehet_core PUBLIC ${CHOLMOD_LIBRARY})
    target_compile_definitions(forcehet_core PUBLIC FORCEHET_HAVE_CHOLMOD=1)
    # CHOLMOD's supernodal factorisation runs on BLAS: with Debian's reference BLAS it is
    # several times slower than with OpenBLAS (docs/performance.md, Vibrational modes).
    find_library(FORCEHET_SYSTEM_BLAS NAMES libblas.so.3 blas)
    if(FORCEHET_SYSTEM_BLAS)
      get_filename_component(FORCEHET_BLAS_REAL ${FORCEHET_SYSTEM_BLAS} REALPATH)
      if(FORCEHET_BLAS_REAL MATCHES "/blas/")
        message(STATUS "forcehet: the system BLAS is the reference BLAS (${FORCEHET_BLAS_REAL}); "
                       "apt-get install libopenblas0-serial makes CHOLMOD several times faster")
      endif()
    endif()
  else()
    message(STATUS "forcehet: CHOLMOD not found (apt-get install libsuitesparse-dev); "
                   "sparse factorisations use Eigen's SimplicialLDLT")
  endif()
endif()
