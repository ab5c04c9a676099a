# needle_dem: the DEM of breakable spherocylinders (library) and needle-dem (thin executable).
add_library(needle_dem STATIC
  particles/Particles.cpp
  contact/PairForces.cpp
  contact/PairOwners.cpp
  neighbor/NeighborList.cpp
  neighbor/PairSearch.cpp
  neighbor/SpatialOrder.cpp
  neighbor/ContactHistory.cpp
  walls/PrimitiveWalls.cpp
  walls/PlaneContacts.cpp
  walls/MeshWall.cpp
  walls/WallPass.cpp
  walls/Stl.cpp
  scene/Scene.cpp
  scene/RunEstimate.cpp
  scene/Insertion.cpp
  sim/BodyForces.cpp
  sim/Simulation.cpp
  sim/StateCheck.cpp
  sim/VelocityVerlet.cpp
  output/ColumnTable.cpp
  output/Frames.cpp
  output/RunFolder.cpp
  breakage/InternalLoads.cpp
  breakage/Breakage.cpp
  breakage/StressRecord.cpp
  effects/EffectRegistry.cpp
  run/Runner.cpp)
target_link_libraries(needle_dem PUBLIC needle_common OpenMP::OpenMP_CXX)
# The contact loops call sqrt and divide in loops the compiler vectorises only if neither may set
# errno or raise a floating-point trap; nothing here reads errno or traps. No fused multiply-add:
# the vectorised and the scalar code (and a portable and a native build) round alike, which keeps
# one thread and several, and every instruction set, on the same trajectory. PUBLIC: the tests
# and tools that include the DEM headers compile their inline code the same way.
target_compile_options(needle_dem PUBLIC -fno-math-errno -fno-trapping-math -ffp-contract=off)
# The batched loops of the pair kernel, the neighbour search and the break test run over short
# batches (20-60 contacts or candidates, 10-20 planes): GCC's cost model would keep them scalar
# below 64 iterations, so it is off for those files. The host's vector width is used only there, where the batched loops
# gain from it; elsewhere GCC 12 fuses the quaternion product into vfmaddsub despite
# -ffp-contract=off, and the trajectory would depend on the build.
set(batched_loop_options -fvect-cost-model=unlimited)
if(NEEDLE_NATIVE)
  list(APPEND batched_loop_options -march=native)
endif()
set_source_files_properties(contact/PairForces.cpp neighbor/NeighborList.cpp neighbor/PairSearch.cpp breakage/InternalLoads.cpp walls/PlaneContacts.cpp sim/VelocityVerlet.cpp PROPERTIES COMPILE_OPTIONS
                            "${batched_loop_options}")

add_executable(needle-dem app/main.cpp)
target_link_libraries(needle-dem PRIVATE needle_dem CLI11::CLI11)
