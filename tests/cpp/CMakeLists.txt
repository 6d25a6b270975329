# C++ unit tests of the kernels (Catch2 2.x from Debian's catch2 package), run through CTest.
find_package(Catch2 CONFIG QUIET)
if(NOT Catch2_FOUND)
  message(FATAL_ERROR "FORCEHET_TESTS needs Catch2: install the Debian package catch2")
endif()
file(GLOB FORCEHET_CPP_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(forcehet_cpp_tests ${FORCEHET_CPP_TESTS})
target_link_libraries(forcehet_cpp_tests PRIVATE forcehet_core Catch2::Catch2)
target_compile_options(forcehet_cpp_tests PRIVATE ${FORCEHET_WARNINGS})
include(Catch)
catch_discover_tests(forcehet_cpp_tests)
if(FORCEHET_SANITIZE)
  # GCC 12 reports a false -Wmaybe-uninitialized inside libstdc++'s std::function when the
  # Catch2 runner (main.cpp, no code of ours) is compiled with -O3 and the sanitisers.
  set_source_files_properties(main.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
