# Registry and brick-formulation tests (no deal.II: part of the sanitizer build too).
mssfem_add_test(models_registry SOURCES test_registry.cpp LIBS mssfem::models LABELS unit)
