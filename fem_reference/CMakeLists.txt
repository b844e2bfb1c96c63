# deal.II 9.4 small-strain elasticity reference. Its public header is deal.II-free, so consumers
# do not pay deal.II's compile cost.
include(MssfemDealII)

add_library(mssfem_fem_reference
  src/elasticity.cpp
  src/problem_setup.cpp
  src/convergence.cpp
  src/modal.cpp
  src/shared_solve.cpp
  src/finite_strain.cpp
  src/nested_iteration.cpp)
add_library(mssfem::fem_reference ALIAS mssfem_fem_reference)
target_include_directories(mssfem_fem_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
mssfem_setup_dealii_target(mssfem_fem_reference)
# Plain signature (see MssfemDealII.cmake): mssfem::options reaches consumers, which use it anyway.
target_link_libraries(mssfem_fem_reference mssfem::mesh mssfem::materials mssfem::options mssfem::suitesparse)
