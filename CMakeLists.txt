# kelvin: verification and convergence harness for particle methods on the rotating SWE.
cmake_minimum_required(VERSION 3.25)
project(kelvin VERSION 0.1 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(KELVIN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(KELVIN_BUILD_BENCH "Build the Google Benchmark suite" ON)

# -fno-math-errno: sqrt/exp without errno handling vectorise (about 4x in kernel loops, see issue 5).
# No -ffast-math: results must not depend on reassociation, and NaN checks must keep working.
add_compile_options(-Wall -Wextra -Wpedantic -fno-math-errno)
# GCC 12 reports -Wrestrict false positives inside std::string's operator+ at -O3 (GCC bug
# 105329, fixed in 13); silence that one diagnostic there rather than contort string code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
# FFTW's own CMake config is broken on Debian: use pkg-config.
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(GSL REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Provenance baked into every output: compiler and flags (commit is read at run time).
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set(KELVIN_COMPILER "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}")
set(KELVIN_FLAGS "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}} -fno-math-errno")
configure_file(solver/build_info.hpp.in ${CMAKE_BINARY_DIR}/generated/kelvin/build_info.hpp @ONLY)

add_subdirectory(solver)
add_subdirectory(reference)
add_subdirectory(studies)

# The one main(): every subcommand of `kelvin`.
add_executable(kelvin solver/kelvin_main.cpp)
target_link_libraries(kelvin PRIVATE kelvin_solver kelvin_study kelvin_reference CLI11::CLI11)
set_target_properties(kelvin PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

if(KELVIN_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(KELVIN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
