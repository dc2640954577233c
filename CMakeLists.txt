cmake_minimum_required(VERSION 3.20)
project(umbra VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# OFF; ON or address: AddressSanitizer + UndefinedBehaviorSanitizer; thread: ThreadSanitizer.
set(UMBRA_SANITIZE OFF CACHE STRING "Sanitizers: OFF, ON/address (ASan+UBSan) or thread (TSan)")
option(UMBRA_FUZZ "Build the libFuzzer targets in fuzz/ (needs CMAKE_CXX_COMPILER=clang++)" OFF)
option(UMBRA_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(UMBRA_BUILD_TESTS "Build the tests" ON)
# OFF builds the libraries and the Python module only (setup.py: the wheel
# needs neither the umbra program nor the embedding samples).
option(UMBRA_BUILD_SAMPLES "Build samples/: the umbra program and the embedding examples" ON)
if(UMBRA_BUILD_TESTS AND NOT UMBRA_BUILD_SAMPLES)
  message(FATAL_ERROR "UMBRA_BUILD_TESTS=ON needs UMBRA_BUILD_SAMPLES=ON (the tests run the umbra program)")
endif()
option(UMBRA_BUILD_BENCH "Build the benchmarks" ON)
set(UMBRA_SHARED_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared" CACHE PATH
    "The shared folder with real scenarios (tests skip what it lacks)")
# CI always has the shared folder: there a test that would skip for want of
# it fails instead (tests/test_util.hpp, soak, cli_smoke).
option(UMBRA_REQUIRE_SHARED_DATA "Fail, not skip, the tests that need UMBRA_SHARED_DIR when it is missing" OFF)
if(UMBRA_REQUIRE_SHARED_DATA AND NOT EXISTS "${UMBRA_SHARED_DIR}/scenarios")
  message(FATAL_ERROR "UMBRA_REQUIRE_SHARED_DATA is ON but ${UMBRA_SHARED_DIR}/scenarios does not exist")
endif()

# The report tests need Debian's chromium and ffmpeg (tests/cli_report.sh);
# without them they skip, unless this is ON (CI, where it follows
# UMBRA_REQUIRE_SHARED_DATA), where they fail.
option(UMBRA_REQUIRE_REPORT_TOOLS "Fail, not skip, the report tests when chromium or ffmpeg is missing"
       ${UMBRA_REQUIRE_SHARED_DATA})

include(cmake/UmbraDependencies.cmake)
include(cmake/UmbraWarnings.cmake)

# Python module (python/): on when pybind11 is found, except in sanitizer and
# fuzz builds (an instrumented module cannot load into an uninstrumented
# interpreter). Debian's /usr/bin/python3 has NumPy and pytest; a python3
# earlier on PATH may not.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python for the umbra module and its tests")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
set(_umbra_python_default OFF)
if(pybind11_FOUND AND NOT UMBRA_SANITIZE AND NOT UMBRA_FUZZ)
  set(_umbra_python_default ON)
endif()
option(UMBRA_BUILD_PYTHON "Build the umbra Python module (pybind11)" ${_umbra_python_default})

add_subdirectory(kernels)
add_subdirectory(engine)
if(UMBRA_BUILD_PYTHON)
  add_subdirectory(python)
endif()
# cmake --install: headers, libraries, the CMake package (find_package(umbra)).
include(cmake/UmbraInstall.cmake)
if(UMBRA_BUILD_SAMPLES)
  add_subdirectory(samples)
endif()
if(UMBRA_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UMBRA_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(UMBRA_FUZZ)
  add_subdirectory(fuzz)
endif()
