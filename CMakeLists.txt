cmake_minimum_required(VERSION 3.25)
project(icedem VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# CUDA is optional: without nvcc the build is CPU-only.
set(ICEDEM_CUDA "AUTO" CACHE STRING "Build the CUDA backend: AUTO, ON or OFF")
set_property(CACHE ICEDEM_CUDA PROPERTY STRINGS AUTO ON OFF)
set(ICEDEM_HAVE_CUDA OFF)
if(NOT ICEDEM_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  if(NOT CMAKE_CUDA_COMPILER AND EXISTS /usr/local/cuda/bin/nvcc)
    set(CMAKE_CUDA_COMPILER /usr/local/cuda/bin/nvcc)
  endif()
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # H100; override with -DCMAKE_CUDA_ARCHITECTURES=native
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)  # CMake 3.25 lacks the flags for CUDA 20; the .cu code is C++17
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(ICEDEM_HAVE_CUDA ON)
  elseif(ICEDEM_CUDA STREQUAL "ON")
    message(FATAL_ERROR "ICEDEM_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
message(STATUS "icedem: CUDA backend ${ICEDEM_HAVE_CUDA}")

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(ZLIB REQUIRED)

# The commit recorded in outputs is stamped at every build (generated/icedem_commit.h).
set(ICEDEM_GENERATED ${CMAKE_BINARY_DIR}/generated)
add_custom_target(icedem_commit_stamp ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${ICEDEM_GENERATED}/icedem_commit.h
          -P ${CMAKE_SOURCE_DIR}/cmake/commit_stamp.cmake
  BYPRODUCTS ${ICEDEM_GENERATED}/icedem_commit.h
  COMMENT "Stamping the git commit")

add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Wall> $<$<COMPILE_LANGUAGE:CXX>:-Wextra>)
# sqrt and friends need not set errno, and no code traps on floating-point exceptions: the
# square roots of the force pass become single instructions, and the bond law's selects may
# compute both sides, so that its loop vectorises (kernels::ParticleStep::block). Neither
# option changes a result.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fno-math-errno> $<$<COMPILE_LANGUAGE:CXX>:-fno-trapping-math>)
# CI builds with warnings as errors (scripts/test.sh); a user's build only reports them.
option(ICEDEM_WERROR "Treat compiler warnings as errors" OFF)
if(ICEDEM_WERROR)
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-Werror>)
endif()

find_package(Threads REQUIRED)
add_subdirectory(sim)
add_subdirectory(render)
add_subdirectory(app)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
