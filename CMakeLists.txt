cmake_minimum_required(VERSION 3.25)
project(vantage VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VANTAGE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VANTAGE_FUZZ "Build the libFuzzer targets (clang only)" OFF)
option(VANTAGE_ENGINE_ONLY "Build only the engine and its tests (the sanitizer build)" OFF)
option(VANTAGE_BENCH "Build the benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/Dependencies.cmake)

# One INTERFACE target carries the standard, warnings and sanitizer switches.
add_library(vantage_options INTERFACE)
target_compile_features(vantage_options INTERFACE cxx_std_20)
target_compile_options(vantage_options INTERFACE -Wall -Wextra -Wno-unused-parameter)
if(VANTAGE_SANITIZE)
  # GCC's `undefined` leaves out float-cast-overflow (clang's fuzz builds have it): a float to
  # integer conversion out of range is undefined too (the weld's far cells, found by fuzz_stl).
  target_compile_options(vantage_options INTERFACE -fsanitize=address,undefined,float-cast-overflow
                                                   -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined,float-cast-overflow)
  target_link_options(vantage_options INTERFACE -fsanitize=address,undefined,float-cast-overflow)
endif()
if(VANTAGE_FUZZ)
  # Undefined behaviour stops the run, so the fuzzer keeps the input as a crash (recovering, it
  # printed a float-to-integer overflow in the PLY reader and went on without saving it).
  target_compile_options(vantage_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                                                   -fno-sanitize-recover=undefined)
  target_link_options(vantage_options INTERFACE -fsanitize=address,undefined)
endif()

enable_testing()
add_subdirectory(engine)
# The core libraries: the sanitizer build (VANTAGE_ENGINE_ONLY) tests them too, and the fuzz
# build fuzzes api/'s request parsing. Both build server/'s libraries (not the executable) for
# the HTTP layer's fuzz target.
add_subdirectory(render)
add_subdirectory(api)
add_subdirectory(server)
if(NOT VANTAGE_ENGINE_ONLY AND NOT VANTAGE_FUZZ)
  if(VANTAGE_BENCH)
    add_subdirectory(bench)
  endif()
endif()
add_subdirectory(tests)
