# needlebreak: DEM of breakable spherocylinders -> breakage kernels -> population balance.
# One build; every dependency is a Debian 12 package found with find_package.
cmake_minimum_required(VERSION 3.25)
project(needlebreak VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")

include(cmake/Dependencies.cmake)

add_compile_options(-Wall -Wextra -Wpedantic)
# The DEM's pair kernel is written for the compiler to vectorise; with the host's full vector
# width (AVX-512 on the machines this was measured on) a settled sphere bed ran 1.6x faster.
# The binaries then run only on CPUs like the build machine's: OFF for portable ones. The DEM
# forbids fused multiply-adds either way (-ffp-contract=off in dem/), so both builds compute
# the same trajectories bit for bit.
option(NEEDLE_NATIVE "Compile the DEM pair kernel for the build machine's instruction set (-march=native)" ON)

add_subdirectory(common)
add_subdirectory(pbm)
add_subdirectory(coupling)
add_subdirectory(dem)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
