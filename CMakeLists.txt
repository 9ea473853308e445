# Glint: sketch- and paint-based highlight modelling (Pacanowski et al., SBIM 2008).
#
# Layering (each folder is one target; the folder tree is the dependency graph):
#   glint_core      core/      pure model, fitting, ops; GLM + Ceres only (no GL, JSON, files)
#   glint_protocol  protocol/  JSON <-> typed documents and ops; core + nlohmann-json
#   glint           cli/       command-line program; protocol + core
cmake_minimum_required(VERSION 3.20)
project(glint VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(GLINT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GLINT_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GLINT_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(GLINT_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; implies GLINT_SANITIZE)" OFF)
option(GLINT_TSAN "Build with ThreadSanitizer (CI runs the server's unit tests under it)" OFF)

include(cmake/GlintWarnings.cmake)
include(cmake/GlintDependencies.cmake)

if(GLINT_FUZZ)
  # libFuzzer ships with clang (Debian: libclang-rt-14-dev); GCC has no equivalent.
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GLINT_FUZZ needs clang (libFuzzer is part of it), not ${CMAKE_CXX_COMPILER_ID} "
                        "(${CMAKE_CXX_COMPILER}). Configure a fresh build folder with "
                        "-DCMAKE_CXX_COMPILER=clang++ (Debian 12: apt install clang libclang-rt-14-dev).")
  endif()
  if(NOT GLINT_BUILD_TESTS)
    message(FATAL_ERROR "GLINT_FUZZ needs GLINT_BUILD_TESTS=ON (the fuzz targets are ctest tests)")
  endif()
  include(CheckCXXSourceCompiles)
  set(CMAKE_REQUIRED_FLAGS -fsanitize=fuzzer)
  set(CMAKE_REQUIRED_LINK_OPTIONS -fsanitize=fuzzer)
  check_cxx_source_compiles([[
    #include <cstddef>
    #include <cstdint>
    extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t*, std::size_t) { return 0; }
  ]] GLINT_HAVE_LIBFUZZER)
  unset(CMAKE_REQUIRED_FLAGS)
  unset(CMAKE_REQUIRED_LINK_OPTIONS)
  if(NOT GLINT_HAVE_LIBFUZZER)
    message(FATAL_ERROR "GLINT_FUZZ: ${CMAKE_CXX_COMPILER} cannot link -fsanitize=fuzzer "
                        "(Debian 12: apt install libclang-rt-14-dev)")
  endif()
endif()
if(GLINT_TSAN)
  if(GLINT_SANITIZE OR GLINT_FUZZ)
    message(FATAL_ERROR "GLINT_TSAN cannot be combined with GLINT_SANITIZE or GLINT_FUZZ "
                        "(ThreadSanitizer and AddressSanitizer exclude each other)")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(GLINT_SANITIZE OR GLINT_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GLINT_FUZZ)
  # Every library gets libFuzzer's coverage instrumentation; only tests/fuzz's executables link
  # libFuzzer itself (-fsanitize=fuzzer), so the other programs keep their own main().
  add_compile_options(-fsanitize=fuzzer-no-link)
  add_link_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(core)
add_subdirectory(protocol)
add_subdirectory(renderer)
add_subdirectory(server)
add_subdirectory(cli)

if(GLINT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(GLINT_BUILD_BENCH)
  add_subdirectory(bench)
endif()
