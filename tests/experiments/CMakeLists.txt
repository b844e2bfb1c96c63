mssfem_add_test(test_experiments
  SOURCES test_studies.cpp test_cli.cpp test_ml_amg.cpp test_registry_study.cpp
  LIBS mssfem::experiments
  LABELS dealii)
add_dependencies(test_experiments mssfem)
target_compile_definitions(test_experiments PRIVATE MSSFEM_EXE="$<TARGET_FILE:mssfem>")

# `mssfem bench --quick` writes bench.csv with the rows issue 6 names and bench.md (timings are
# never asserted: only that every required row is there, with a number or nan).
add_test(NAME bench_quick_writes_required_rows
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_bench_quick.sh $<TARGET_FILE:mssfem>
          ${CMAKE_CURRENT_BINARY_DIR}/bench_quick)
set_tests_properties(bench_quick_writes_required_rows PROPERTIES LABELS dealii TIMEOUT 600
                     RUN_SERIAL TRUE)
