# Timed driver of the distributed MSS, run under mpirun by `mssfem bench --only distributed`.
add_executable(bench_distributed bench_distributed.cpp)
target_link_libraries(bench_distributed PRIVATE mssfem::distributed mssfem::fem_reference
                      mssfem::options nlohmann_json::nlohmann_json CLI11::CLI11)
# The clamped cube of the scaling section (header only).
target_include_directories(bench_distributed PRIVATE ${PROJECT_SOURCE_DIR}/bench/driver/include)
