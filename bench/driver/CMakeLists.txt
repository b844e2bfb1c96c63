# The `mssfem bench` driver: timed runs that print and write figures (bench.csv, bench.md).
add_library(mssfem_bench_driver src/bench.cpp src/mode_corrected_section.cpp
                                       src/voxelize_section.cpp src/realtime_section.cpp
                                       src/distributed_section.cpp src/dynamics_section.cpp)
# The realtime section runs examples/lion.prm of this source tree.
find_program(MSSFEM_MPIRUN NAMES mpirun mpiexec REQUIRED)
target_compile_definitions(mssfem_bench_driver PRIVATE MSSFEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                       MSSFEM_MPIRUN="${MSSFEM_MPIRUN}")
add_library(mssfem::bench_driver ALIAS mssfem_bench_driver)
target_include_directories(mssfem_bench_driver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_bench_driver
  PRIVATE mssfem::experiments mssfem::registry mssfem::solvers mssfem::mss mssfem::fem_reference mssfem::mesh
          mssfem::options nlohmann_json::nlohmann_json)
