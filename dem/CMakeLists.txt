# needle_dem: the DEM of breakable spherocylinders (library) and needle-dem (thin executable).
add_library(needle_dem STATIC
  particles/Particles.cpp
  contact/PairForces.cpp
  neighbor/NeighborList.cpp
  walls/PrimitiveWalls.cpp
  walls/MeshWall.cpp
  walls/Stl.cpp
  scene/Scene.cpp
  scene/Insertion.cpp
  sim/BodyForces.cpp
  sim/Simulation.cpp
  sim/Runner.cpp
  output/ColumnTable.cpp
  output/Frames.cpp
  breakage/InternalLoads.cpp
  breakage/Breakage.cpp)
target_link_libraries(needle_dem PUBLIC needle_common OpenMP::OpenMP_CXX)

add_executable(needle-dem app/main.cpp)
target_link_libraries(needle-dem PRIVATE needle_dem CLI11::CLI11)
