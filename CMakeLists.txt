cmake_minimum_required(VERSION 3.20)
# C is required by Debian's VTK 9.1 config (VTK::mpi needs MPI::MPI_C).
project(panoptes VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

option(PANOPTES_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PANOPTES_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
# OFF: the rig-side build (core, hw and the calibrate / allan commands) for a rig computer,
# without Embree, tinygltf or VTK.
option(PANOPTES_WITH_SIM "Build the simulator (scenes, sim, the demo and the VTK plots)" ON)

# Sanitizer build (scripts/test.sh asan): e.g. -DPANOPTES_SANITIZE=address,undefined. Every
# finding is fatal (no recovery), so a test that trips one fails.
set(PANOPTES_SANITIZE "" CACHE STRING "comma-separated -fsanitize= list; empty for none")
if(PANOPTES_SANITIZE)
  add_compile_options(-fsanitize=${PANOPTES_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PANOPTES_SANITIZE})
endif()

include(cmake/PanoptesDependencies.cmake)
include(cmake/PanoptesTargets.cmake)

add_subdirectory(core)
if(PANOPTES_WITH_SIM)
  add_subdirectory(scenes)
  add_subdirectory(sim)
endif()
add_subdirectory(hw)
add_subdirectory(validation)

if(PANOPTES_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
