# Registry and brick-formulation tests (no deal.II: part of the sanitizer build too).
mssfem_add_test(models_registry SOURCES test_registry.cpp LIBS mssfem::models LABELS unit)
mssfem_add_test(models_brick_fem SOURCES test_brick_fem.cpp LIBS mssfem::models LABELS unit)
mssfem_add_test(models_springs_fitted SOURCES test_springs_fitted.cpp LIBS mssfem::models LABELS unit)
mssfem_add_test(models_mode_corrected SOURCES test_mode_corrected.cpp LIBS mssfem::models LABELS unit)
mssfem_add_test(models_linear_dynamics SOURCES test_linear_dynamics.cpp LIBS mssfem::models LABELS unit)
mssfem_add_test(models_brick_svk SOURCES test_brick_svk.cpp LIBS mssfem::models LABELS unit)
