cmake_minimum_required(VERSION 3.25)
project(flexarm_ilc VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(FLEXARM_BUILD_TESTS "Build the GoogleTest suite" ON)
option(FLEXARM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)

# Warnings for the project's own targets only (generated code is built without them).
add_library(flexarm_warnings INTERFACE)
target_compile_options(flexarm_warnings INTERFACE -Wall -Wextra -Wpedantic)

# Where `tools/lab deps` installs the npm packages of tools/npm (npm ci) and where tools/ copies
# the npm scripts: the bridge serves uPlot from it, the tests run their Node clients in it.
set(FLEXARM_NPM_DIR ${CMAKE_BINARY_DIR}/npm CACHE INTERNAL "npm scripts and node_modules")

add_subdirectory(idl)
add_subdirectory(common)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/services/CMakeLists.txt)
  add_subdirectory(services)
endif()
add_subdirectory(tools)

if(FLEXARM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
