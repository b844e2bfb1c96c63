mssfem_add_test(test_simulate
  SOURCES test_skin.cpp test_driven.cpp test_simulate_cli.cpp
  LIBS mssfem::experiments mssfem::mss mssfem::mesh
  LABELS dealii)
add_dependencies(test_simulate mssfem)
target_compile_definitions(test_simulate PRIVATE MSSFEM_EXE="$<TARGET_FILE:mssfem>")
