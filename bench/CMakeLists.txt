# Benchmarks: programs run on demand, never part of ctest.
