mssfem_add_test(test_materials SOURCES test_hyperelastic.cpp LIBS mssfem::materials LABELS unit)
