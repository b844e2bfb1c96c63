# Timed driver (not a ctest): DOFs, assembly / solve time and iterations, direct vs AMG-CG.
add_executable(bench_fem_reference bench_fem_reference.cpp)
target_link_libraries(bench_fem_reference PRIVATE mssfem::fem_reference mssfem::options)
