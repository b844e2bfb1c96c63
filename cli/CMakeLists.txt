# The command line as a library (the `mssfem` executable and the Python module run the same code)
# and the executable. It sits above the studies (experiments/) and the bench driver (bench/).
add_library(mssfem_cli src/cli.cpp)
add_library(mssfem::cli ALIAS mssfem_cli)
target_include_directories(mssfem_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_cli
  PRIVATE mssfem::experiments mssfem::registry mssfem::bench_driver mssfem::fem_reference
          CLI11::CLI11 MPI::MPI_C mssfem::options)

add_executable(mssfem src/main.cpp)
# `mssfem bench --only distributed` runs bench_distributed (next to mssfem) under mpirun.
add_dependencies(mssfem bench_distributed)
target_link_libraries(mssfem PRIVATE mssfem::cli mssfem::fem_reference mssfem::options)
