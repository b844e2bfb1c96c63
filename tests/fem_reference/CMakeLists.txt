# deal.II reference tests (label dealii); the MPI comparison runs under mpirun (label mpi).
mssfem_add_test(test_fem_reference SOURCES test_fem_reference.cpp LIBS mssfem::fem_reference
                LABELS dealii)

find_package(MPI REQUIRED COMPONENTS C)
add_executable(test_fem_mpi test_fem_mpi.cpp)
target_link_libraries(test_fem_mpi PRIVATE mssfem::fem_reference mssfem::options MPI::MPI_C)
find_program(MSSFEM_MPIRUN NAMES mpirun mpiexec REQUIRED)
add_test(NAME fem_reference_mpi_np2
         COMMAND ${MSSFEM_MPIRUN} --allow-run-as-root --oversubscribe -np 2 -x OMP_NUM_THREADS=1
                 $<TARGET_FILE:test_fem_mpi>
         WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fem_reference_mpi_np2 PROPERTIES LABELS "mpi;dealii" TIMEOUT 300)
mssfem_add_test(test_fem_modal SOURCES test_fem_modal.cpp
                LIBS mssfem::fem_reference mssfem::models LABELS dealii)
mssfem_add_test(test_fem_finite_strain SOURCES test_fem_finite_strain.cpp
                LIBS mssfem::fem_reference LABELS dealii)
