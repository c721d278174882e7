cmake_minimum_required(VERSION 3.24)
project(concal VERSION 0.1.0 LANGUAGES CXX)

# CUDA: AUTO enables it when nvcc is found, ON requires it, OFF never uses it. Only the .cu files
# under src/solver/cuda go through nvcc (see ARCHITECTURE.md).
set(CONCAL_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO, ON or OFF")
set_property(CACHE CONCAL_CUDA PROPERTY STRINGS AUTO ON OFF)
option(CONCAL_BUILD_TESTS "Build the GoogleTest suite" ON)
option(CONCAL_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(CONCAL_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(CONCAL_FUZZ "Also build the readers' libFuzzer targets (clang; scripts/fuzz.sh)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CONCAL_HAVE_CUDA OFF)
if(NOT CONCAL_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      # Hopper (H100) SASS plus PTX for anything newer.
      set(CMAKE_CUDA_ARCHITECTURES "90-real;90-virtual")
    endif()
    enable_language(CUDA)
    # CMake 3.25 cannot select C++20 for nvcc; device code is C++17 (src/analytic headers that
    # kernels include stay C++17-clean).
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(CONCAL_HAVE_CUDA ON)
  elseif(CONCAL_CUDA STREQUAL "ON")
    message(FATAL_ERROR "CONCAL_CUDA=ON but no CUDA compiler (nvcc) was found")
  endif()
endif()
message(STATUS "concal: CUDA backend ${CONCAL_HAVE_CUDA}")

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(Boost 1.74 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
# Plots: PLplot's C++ binding (Debian's libplplot-dev; the cairo drivers for PNG and PDF).
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)

# Warnings at zero for our own code; applied per target so third-party headers stay quiet.
add_library(concal_warnings INTERFACE)
target_compile_options(concal_warnings INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion>)
if(CONCAL_SANITIZE)
  target_compile_options(concal_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=address,undefined -fno-sanitize-recover=undefined
     -fno-omit-frame-pointer>)
  target_link_options(concal_warnings INTERFACE -fsanitize=address,undefined)
endif()
if(CONCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "CONCAL_FUZZ needs clang (-DCMAKE_CXX_COMPILER=clang++): libFuzzer is clang's")
  endif()
  # Our code instrumented for coverage and checked by ASan/UBSan; the targets add libFuzzer's main.
  target_compile_options(concal_warnings INTERFACE
    $<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link,address,undefined
     -fno-sanitize-recover=undefined -fno-omit-frame-pointer>)
  target_link_options(concal_warnings INTERFACE -fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

add_subdirectory(src/analytic)
add_subdirectory(src/fit)
add_subdirectory(src/plot)
add_subdirectory(src/solver)
add_subdirectory(src/virtual_rheometer)
add_subdirectory(src/cli)

if(CONCAL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CONCAL_BUILD_BENCH)
  add_subdirectory(bench)
endif()
