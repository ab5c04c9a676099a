# docs/scene.md checked against the scene reader (dem/scene/Scene.cpp, dem/breakage/Breakage.cpp):
# every key the reader accepts is documented there and every key documented is accepted, so the
# reference cannot drift from the code. Python standard library only; well under a second.
add_test(NAME docs:scene-reference
         COMMAND ${NEEDLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_scene_reference.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# docs/paper-comparison.md's generator (bench/paper/paper_comparison.py) on copies of bench/results:
# the page is written, every claim has a verdict, and a missing or broken results file gives "not yet
# reproduced" instead of a crash. Python standard library only; under a second.
add_test(NAME docs:paper-comparison
         COMMAND ${NEEDLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_paper_comparison.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# dem/'s folders include downwards only, in the layer order docs/design.md states.
add_test(NAME docs:dem-layers
         COMMAND ${NEEDLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_layers.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# bench/paper/rate_collapse.py, Fig. 19's collapse test: the χ² tail, and counts drawn from one
# curve and from two. numpy and h5py; under a second.
add_test(NAME docs:rate-collapse
         COMMAND ${NEEDLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_rate_collapse.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})

# bench/paper/fig11b_12.py, Fig. 11b's permutation test: the relabellings counted, the same
# distribution rarely rejected, different ones found; the floor-gap verdict on hand-made families.
# numpy, h5py, matplotlib; a few seconds.
add_test(NAME docs:size-permutation
         COMMAND ${NEEDLE_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_size_permutation.py
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
