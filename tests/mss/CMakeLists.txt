mssfem_add_test(mss_testvectors SOURCES test_testvectors.cpp
                LIBS mssfem::mss nlohmann_json::nlohmann_json LABELS unit)
mssfem_add_test(mss_elasticity SOURCES test_elasticity.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_forces SOURCES test_forces.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_modes SOURCES test_modes.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_solvers SOURCES test_solvers.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_bad_input SOURCES test_bad_input.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_finite_strain SOURCES test_finite_strain.cpp LIBS mssfem::mss LABELS unit)
mssfem_add_test(mss_multigrid SOURCES test_multigrid.cpp LIBS mssfem::mss LABELS unit)
