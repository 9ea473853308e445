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

include(cmake/GlintWarnings.cmake)
include(cmake/GlintDependencies.cmake)

if(GLINT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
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
