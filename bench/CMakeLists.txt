# Benchmarks: programs run on demand (the README, "Developing": Benchmarks), never part of ctest.
add_executable(needle-bench-pbm pbm/AccuracyCost.cpp)
target_link_libraries(needle-bench-pbm PRIVATE needle_pbm needle_oracles CLI11::CLI11)
target_compile_definitions(needle-bench-pbm PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(needle-bench-checksum robustness/ChecksumCost.cpp)
target_link_libraries(needle-bench-checksum PRIVATE needle_common CLI11::CLI11)

add_executable(needle-bench-histfit histfit/HistogramFitBench.cpp)
target_link_libraries(needle-bench-histfit PRIVATE needle_coupling needle_synthetic_histograms CLI11::CLI11)

add_executable(needle-bench-neighbor neighbor/NeighborBuildBench.cpp)
target_link_libraries(needle-bench-neighbor PRIVATE needle_dem CLI11::CLI11)
