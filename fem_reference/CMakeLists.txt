# deal.II 9.4 small-strain elasticity reference. The only target that includes deal.II headers;
# its public header is deal.II-free, so consumers do not pay deal.II's compile cost.
find_package(deal.II 9.4 REQUIRED HINTS /usr/share/cmake/deal.II)

# Do NOT call deal_ii_initialize_cached_variables() (it forces Debug). deal_ii_setup_target()
# picks the flavour from CMAKE_BUILD_TYPE: Release -> libdeal.ii.so (not .g). Its flags carry
# -std=c++17 (would override the project's C++20) and -g (10x object size): drop both.
if(NOT CMAKE_BUILD_TYPE MATCHES "^(Debug|Release)$")
  message(FATAL_ERROR "fem_reference: CMAKE_BUILD_TYPE must be Debug or Release for deal.II "
                      "(got '${CMAKE_BUILD_TYPE}')")
endif()
string(REPLACE "-std=c++17" "" DEAL_II_CXX_FLAGS "${DEAL_II_CXX_FLAGS}")
string(REGEX REPLACE "(^| )-g( |$)" " " DEAL_II_CXX_FLAGS "${DEAL_II_CXX_FLAGS}")
# -Wmissing-braces (deal.II's list) rejects std::array<bool, 3> x = {a, b, c} in mesh/ headers.
string(REPLACE "-Wmissing-braces" "" DEAL_II_CXX_FLAGS "${DEAL_II_CXX_FLAGS}")

add_library(mssfem_fem_reference
  src/elasticity.cpp
  src/problem_input.cpp
  src/convergence.cpp)
add_library(mssfem::fem_reference ALIAS mssfem_fem_reference)
target_include_directories(mssfem_fem_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
deal_ii_setup_target(mssfem_fem_reference)
# deal_ii_setup_target() makes deal.II's flags PUBLIC; the public header needs none of them.
set_property(TARGET mssfem_fem_reference PROPERTY INTERFACE_COMPILE_OPTIONS "")
set_property(TARGET mssfem_fem_reference PROPERTY INTERFACE_COMPILE_DEFINITIONS "")
# deal_ii_setup_target() uses the plain target_link_libraries() signature, so this must too
# (plain = PUBLIC: mssfem::options reaches consumers, which use it anyway).
target_link_libraries(mssfem_fem_reference mssfem::mesh mssfem::options)
# deal.II / Trilinos headers are SYSTEM includes; these are for warnings the deal.II templates
# instantiate inside our own translation unit.
target_compile_options(mssfem_fem_reference PRIVATE -Wno-deprecated-declarations)
