# The workflows' tests (workflows/: Makefile, Snakefile, needle-report), Python unittest files run
# by ctest: the report's distance and band code against hand-computed cases, scene handling and
# variants, the whole Makefile chain on the tiny scene with the report's refusals of bad input
# (needs the three executables: it depends on them being built), and Snakemake dry runs of the
# shipped sweep configs with and without the SLURM profile, and every shipped sweep's variants
# validated by needle-dem, each config writing into a folder of its own. About 45 s together on 2 cores.
#
# They need a python3 with numpy, h5py and matplotlib (Debian: python3-numpy python3-h5py
# python3-matplotlib), make, and for the Snakemake test snakemake (skipped without it); the
# pipeline test also loads the report in headless chromium where there is one.
set(NEEDLE_WORKFLOW_PYTHON "" CACHE FILEPATH "python3 with numpy, h5py and matplotlib for the workflow tests")
if(NOT NEEDLE_WORKFLOW_PYTHON)
  foreach(candidate IN ITEMS /usr/bin/python3 python3)
    find_program(_needle_py NAMES ${candidate} NO_CACHE)
    if(_needle_py)
      execute_process(COMMAND ${_needle_py} -c "import numpy, h5py, matplotlib"
                      RESULT_VARIABLE _needle_py_rc OUTPUT_QUIET ERROR_QUIET)
      if(_needle_py_rc EQUAL 0)
        set(NEEDLE_WORKFLOW_PYTHON ${_needle_py})
        break()
      endif()
    endif()
    unset(_needle_py)
  endforeach()
endif()

set(_here ${CMAKE_CURRENT_SOURCE_DIR})
if(NOT NEEDLE_WORKFLOW_PYTHON)
  message(WARNING "workflow tests: no python3 with numpy, h5py and matplotlib found; they will fail until "
                  "python3-numpy python3-h5py python3-matplotlib are installed (or set NEEDLE_WORKFLOW_PYTHON)")
  add_test(NAME workflows_python COMMAND ${CMAKE_COMMAND} -E echo "no python3 with numpy, h5py and matplotlib")
  set_tests_properties(workflows_python PROPERTIES WILL_FAIL ON)
  return()
endif()

function(needle_workflow_test name script)
  add_test(NAME ${name} COMMAND ${NEEDLE_WORKFLOW_PYTHON} ${_here}/${script} ${ARGN} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES LABELS workflows SKIP_RETURN_CODE 77 TIMEOUT 120
                       ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endfunction()

needle_workflow_test(workflows_distances test_distances.py)
needle_workflow_test(workflows_band test_band.py)
needle_workflow_test(workflows_scene test_scene.py)
needle_workflow_test(workflows_pipeline test_pipeline.py --build ${PROJECT_BINARY_DIR})
needle_workflow_test(workflows_snakemake test_snakemake.py)
needle_workflow_test(workflows_accuracy test_accuracy.py)
needle_workflow_test(workflows_shipped_sweeps test_shipped_sweeps.py --build ${PROJECT_BINARY_DIR})
