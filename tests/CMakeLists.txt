# Catch2 v2 tests, run by ctest. Each test program links the stage libraries it checks;
# the oracles (analytic and exact solutions) are a separate library that knows nothing of them.
add_library(needle_oracles STATIC oracles/ZiffMcGrady.cpp oracles/ReidSolution.cpp)
target_include_directories(needle_oracles PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(needle_oracles PUBLIC GSL::gsl)

add_library(needle_catch_main STATIC catch_main.cpp)
target_link_libraries(needle_catch_main PUBLIC Catch2::Catch2)

include(Catch)

function(needle_test name)
  add_executable(${name} ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE needle_catch_main needle_oracles needle_pbm)
  target_compile_definitions(${name} PRIVATE NEEDLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catch_discover_tests(${name} TEST_PREFIX "${name}: ")
endfunction()

needle_test(test_common common/test_json_input.cpp common/test_h5_file.cpp common/test_provenance.cpp)
needle_test(test_pbm_oracles pbm/test_ziff_mcgrady.cpp pbm/test_reid.cpp pbm/test_time_dependent.cpp)
needle_test(test_pbm_model pbm/test_fixed_pivot.cpp pbm/test_conservation.cpp pbm/test_jacobian.cpp
            pbm/test_lognormal_fit.cpp pbm/test_serial_vector_ops.cpp pbm/test_band.cpp)
needle_test(test_pbm_cli pbm/test_cli.cpp)
target_compile_definitions(test_pbm_cli PRIVATE NEEDLE_PBM_EXE="$<TARGET_FILE:needle-pbm>")
add_dependencies(test_pbm_cli needle-pbm)

add_library(needle_synthetic STATIC synthetic/SyntheticBreakage.cpp)
target_include_directories(needle_synthetic PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(needle_synthetic PUBLIC needle_common GSL::gsl)

# Histograms drawn from the PBM with known kernels (needs the histogram fit's data types).
add_library(needle_synthetic_histograms STATIC synthetic/SyntheticHistograms.cpp)
target_include_directories(needle_synthetic_histograms PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(needle_synthetic_histograms PUBLIC needle_coupling GSL::gsl)

needle_test(test_coupling coupling/test_extraction.cpp coupling/test_daughter_fit.cpp)
target_link_libraries(test_coupling PRIVATE needle_coupling needle_synthetic)

needle_test(test_paper_method coupling/test_paper_method.cpp)
target_link_libraries(test_paper_method PRIVATE needle_coupling needle_synthetic)

needle_test(test_histfit coupling/test_histogram_fit.cpp)
target_link_libraries(test_histfit PRIVATE needle_synthetic_histograms needle_synthetic)

needle_test(test_coupling_cli coupling/test_extract_cli.cpp)
target_link_libraries(test_coupling_cli PRIVATE needle_synthetic)
target_compile_definitions(test_coupling_cli PRIVATE NEEDLE_EXTRACT_EXE="$<TARGET_FILE:needle-extract>"
                                                     NEEDLE_PBM_EXE="$<TARGET_FILE:needle-pbm>")
add_dependencies(test_coupling_cli needle-extract needle-pbm)

needle_test(test_dem_contact dem/test_contact_oracles.cpp)
target_link_libraries(test_dem_contact PRIVATE needle_dem)
needle_test(test_dem_geometry dem/test_geometry.cpp)
target_link_libraries(test_dem_geometry PRIVATE needle_dem)
needle_test(test_dem_rods dem/test_rods.cpp)
target_link_libraries(test_dem_rods PRIVATE needle_dem)
needle_test(test_dem_engine dem/test_walls_near.cpp dem/test_neighbor.cpp dem/test_threads.cpp dem/test_kernel_breakage.cpp
            dem/test_restart.cpp dem/test_run.cpp dem/test_effects.cpp dem/test_spatial_order.cpp)
target_link_libraries(test_dem_engine PRIVATE needle_dem)
target_compile_definitions(test_dem_engine PRIVATE NEEDLE_DEM_EXE="$<TARGET_FILE:needle-dem>")
add_dependencies(test_dem_engine needle-dem)
needle_test(test_dem_breakage dem/test_breakage.cpp)
target_link_libraries(test_dem_breakage PRIVATE needle_dem)

# Python tests (robustness, workflows) run with Debian's interpreter, whose h5py, numpy and
# matplotlib the install script provides (a python3 earlier on PATH may lack them).
find_program(NEEDLE_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_subdirectory(robustness)
add_subdirectory(workflows)
add_subdirectory(docs)
