mssfem_add_test(test_experiments
  SOURCES test_studies.cpp test_cli.cpp test_registry_study.cpp test_verification.cpp
          test_modal_study.cpp test_transient_study.cpp test_mesh_file_study.cpp
          test_result_set.cpp
  LIBS mssfem::experiments
  LABELS dealii)
add_dependencies(test_experiments mssfem)
target_compile_definitions(test_experiments PRIVATE MSSFEM_EXE="$<TARGET_FILE:mssfem>")
