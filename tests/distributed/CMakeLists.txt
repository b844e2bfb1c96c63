# The distributed MSS against the serial one, on 1 and 2 MPI ranks (label mpi).
find_package(MPI REQUIRED COMPONENTS C)
add_executable(test_mss_distributed test_mss_distributed.cpp)
target_link_libraries(test_mss_distributed PRIVATE mssfem::distributed mssfem::fem_reference
                      mssfem::options MPI::MPI_C VTK::CommonCore VTK::CommonDataModel VTK::IOXML)
find_program(MSSFEM_MPIRUN NAMES mpirun mpiexec REQUIRED)
foreach(np 1 2)
  add_test(NAME mss_distributed_np${np}
           COMMAND ${MSSFEM_MPIRUN} --allow-run-as-root --oversubscribe -np ${np}
                   -x OMP_NUM_THREADS=1 $<TARGET_FILE:test_mss_distributed>
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(mss_distributed_np${np} PROPERTIES LABELS "mpi;dealii" TIMEOUT 300)
endforeach()
# The command line under mpirun: `--distributed` equals the serial study, rank 0 writes.
add_test(NAME mss_distributed_cli
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli_distributed.py ${MSSFEM_MPIRUN}
                 $<TARGET_FILE:mssfem> ${CMAKE_CURRENT_BINARY_DIR}/cli_work)
set_tests_properties(mss_distributed_cli PROPERTIES LABELS "mpi;dealii" TIMEOUT 600)
