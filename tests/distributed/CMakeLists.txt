# The distributed MSS against the serial one, on 1 and 2 MPI ranks (label mpi).
find_package(MPI REQUIRED COMPONENTS C)
add_executable(test_mss_distributed test_mss_distributed.cpp)
target_link_libraries(test_mss_distributed PRIVATE mssfem::distributed mssfem::fem_reference
                      mssfem::options MPI::MPI_C)
find_program(MSSFEM_MPIRUN NAMES mpirun mpiexec REQUIRED)
foreach(np 1 2)
  add_test(NAME mss_distributed_np${np}
           COMMAND ${MSSFEM_MPIRUN} --allow-run-as-root --oversubscribe -np ${np}
                   -x OMP_NUM_THREADS=1 $<TARGET_FILE:test_mss_distributed>
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(mss_distributed_np${np} PROPERTIES LABELS "mpi;dealii" TIMEOUT 300)
endforeach()
