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
include(cmake/CodeVersion.cmake)

add_compile_options(-Wall -Wextra -Wpedantic)

add_subdirectory(common)
add_subdirectory(pbm)
add_subdirectory(coupling)
add_subdirectory(dem)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
