# The mass-spring models on deal.II's distributed mesh (p4est, Trilinos). Its public header is
# deal.II-free; two translation units include deal.II (the solver and its .pvtu output).
include(MssfemDealII)
find_package(MPI REQUIRED COMPONENTS C)

add_library(mssfem_distributed src/mss_distributed.cpp src/pvtu_output.cpp)
add_library(mssfem::distributed ALIAS mssfem_distributed)
target_include_directories(mssfem_distributed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
mssfem_setup_dealii_target(mssfem_distributed)
# Plain signature (see MssfemDealII.cmake).
target_link_libraries(mssfem_distributed mssfem::mss mssfem::mesh mssfem::options MPI::MPI_C)
