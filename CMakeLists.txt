# forcehet: one static C++ core (no Python in it) and one pybind11 extension, forcehet._core.
cmake_minimum_required(VERSION 3.18)
project(forcehet VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O3 for Release (CMake's default is -O3 -DNDEBUG with GCC; stated here so it does not drift).
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

option(FORCEHET_NATIVE "Compile for this machine's CPU (-march=native); off for portable wheels" OFF)
option(FORCEHET_PYTHON "Build the Python extension forcehet._core" ON)
option(FORCEHET_INPLACE "Developer build: put _core next to python/forcehet/__init__.py" OFF)
option(FORCEHET_TESTS "Build the C++ unit tests (Catch2, CTest)" OFF)
option(FORCEHET_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(FORCEHET_WERROR "Treat compiler warnings as errors" OFF)
option(FORCEHET_BENCHMARK_TIMERS
       "Add the benchmark timers _core.time_force_loop and time_force_calls (benchmarks/)" OFF)

find_package(Eigen3 3.3 CONFIG QUIET)
if(NOT Eigen3_FOUND)
  message(FATAL_ERROR "forcehet needs Eigen 3.3 or newer: install the Debian package libeigen3-dev "
                      "(apt-get install libeigen3-dev)")
endif()
find_package(spectra CONFIG QUIET)
if(NOT spectra_FOUND)
  message(FATAL_ERROR "forcehet needs Spectra: install the Debian package libspectra-dev "
                      "(apt-get install libspectra-dev)")
endif()

set(FORCEHET_WARNINGS -Wall -Wextra -Wpedantic)
if(FORCEHET_WERROR)
  list(APPEND FORCEHET_WARNINGS -Werror)
endif()

# The core: every cpp/src/*.cpp. New kernels are picked up without editing this file.
file(GLOB FORCEHET_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cpp/src/*.cpp)
add_library(forcehet_core STATIC ${FORCEHET_CORE_SOURCES})
target_include_directories(forcehet_core PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include)
target_link_libraries(forcehet_core PUBLIC Eigen3::Eigen Spectra::Spectra)
target_compile_options(forcehet_core PRIVATE ${FORCEHET_WARNINGS})
# Threads inside one call: a small pool of std::threads (cpp/src/threads.cpp; OpenMP's teams
# wait for every thread at each loop's end, which a busy machine makes slow).
find_package(Threads REQUIRED)
target_link_libraries(forcehet_core PUBLIC Threads::Threads)
# errno is never read here, and a negative argument never reaches sqrt; without this flag GCC
# guards every sqrt of the pair loops with a compare and a branch to libm (results unchanged).
target_compile_options(forcehet_core PUBLIC -fno-math-errno)
if(FORCEHET_NATIVE)
  target_compile_options(forcehet_core PUBLIC -march=native)
endif()
if(FORCEHET_SANITIZE)
  # -fno-sanitize-recover: an undefined-behaviour finding aborts the test (it would otherwise
  # only print, and CTest would still pass).
  target_compile_options(forcehet_core PUBLIC -fsanitize=address,undefined -fno-omit-frame-pointer
                                              -fno-sanitize-recover=all)
  target_link_options(forcehet_core PUBLIC -fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

include(cmake/optional_cholmod.cmake)

if(FORCEHET_PYTHON)
  find_package(Python 3.9 COMPONENTS Interpreter Development.Module REQUIRED)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB FORCEHET_BIND_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cpp/bind/*.cpp)
  pybind11_add_module(_core MODULE ${FORCEHET_BIND_SOURCES})
  target_link_libraries(_core PRIVATE forcehet_core)
  target_compile_options(_core PRIVATE ${FORCEHET_WARNINGS})
  target_compile_definitions(_core PRIVATE FORCEHET_VERSION="${PROJECT_VERSION}")
  if(FORCEHET_BENCHMARK_TIMERS)
    target_compile_definitions(_core PRIVATE FORCEHET_BENCHMARK_TIMERS=1)
  endif()
  if(FORCEHET_INPLACE)
    set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY
                                           ${PROJECT_SOURCE_DIR}/python/forcehet)
  endif()
  install(TARGETS _core LIBRARY DESTINATION forcehet)
endif()

if(FORCEHET_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
