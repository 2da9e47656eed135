cmake_minimum_required(VERSION 3.22)
project(limo_velo_sim VERSION 0.1.0 LANGUAGES C CXX)

# Release unless the user chose a build type (never forced).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LIMO_BUILD_SIM "Build the simulation harness (MuJoCo, Embree, OSMesa, GLFW)" ON)
option(LIMO_BUILD_TESTS "Build the GoogleTest unit tests and the scenario suite" ON)
option(LIMO_BUILD_BENCH "Build the Google Benchmark programs" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Every program lands in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(LimoTargets)

# --- System packages (all from Debian's archive; scripts/setup.sh installs them) ---
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)

if(LIMO_BUILD_SIM)
  find_package(mujoco REQUIRED)            # needs libqhull-dev for its include path
  find_package(embree 3 REQUIRED)
  find_package(TBB REQUIRED)
  find_package(glfw3 3.3 REQUIRED)
  find_package(yaml-cpp REQUIRED)
  find_package(nlohmann_json 3 REQUIRED)
  find_package(CLI11 REQUIRED)
  find_package(PNG REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
endif()

if(LIMO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

if(LIMO_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  find_package(nanoflann REQUIRED)
endif()

# Where tests find data files shipped in the repository.
set(LIMO_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(core)
if(LIMO_BUILD_SIM)
  add_subdirectory(sim)
endif()
if(LIMO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LIMO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
