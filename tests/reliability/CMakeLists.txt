# Reliability (issue 8): hostile input through the executable, determinism across runs and thread
# counts, and reproduce killed at random points. The fuzz targets live in fuzz/ (clang, see
# fuzz/run.sh); the ctest "fuzz_short" runs them briefly when clang++-14 is available.
mssfem_add_test(test_reliability
  SOURCES test_hostile_input.cpp
  LIBS mssfem::experiments
  LABELS dealii)
add_dependencies(test_reliability mssfem)
target_compile_definitions(test_reliability PRIVATE MSSFEM_EXE="$<TARGET_FILE:mssfem>")

find_program(MSSFEM_PYTHON3 python3 HINTS /usr/bin)
if(MSSFEM_PYTHON3)
  add_test(NAME reliability_determinism
           COMMAND ${MSSFEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/determinism.py
                   $<TARGET_FILE:mssfem> ${CMAKE_CURRENT_BINARY_DIR}/determinism)
  set_tests_properties(reliability_determinism PROPERTIES LABELS dealii TIMEOUT 300)
  add_test(NAME reliability_kill
           COMMAND ${MSSFEM_PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/kill_test.py
                   $<TARGET_FILE:mssfem> ${CMAKE_CURRENT_BINARY_DIR}/kill --kills 6 --seed 8)
  set_tests_properties(reliability_kill PROPERTIES LABELS dealii TIMEOUT 600 RUN_SERIAL TRUE)
endif()

# libFuzzer targets (clang, ASan + UBSan) over the voxel-mask, surface and resolution readers:
# the seed corpus (which holds every input a longer run has found) plus 40,000 mutations from
# seed 1 per target, the same inputs on every machine (about 10 s each under ASan); built by
# fuzz/run.sh into build-fuzz/ (the first run compiles the CGAL readers with clang).
find_program(MSSFEM_CLANGXX14 clang++-14)
if(MSSFEM_CLANGXX14)
  add_test(NAME fuzz_short COMMAND ${PROJECT_SOURCE_DIR}/fuzz/run.sh 120)
  set_tests_properties(fuzz_short PROPERTIES LABELS fuzz TIMEOUT 900
                       ENVIRONMENT MSSFEM_FUZZ_RUNS=40000)
endif()
