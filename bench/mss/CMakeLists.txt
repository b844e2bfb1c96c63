add_executable(mss_bench_forces bench_forces.cpp)
target_link_libraries(mss_bench_forces PRIVATE mssfem::mss mssfem::options)
