# Hyperelastic constitutive laws (Eigen only): what the finite-strain deal.II reference and the
# Eigen finite-strain brick share, so that both evaluate one definition of each law.
add_library(mssfem_materials src/hyperelastic.cpp)
add_library(mssfem::materials ALIAS mssfem_materials)
target_include_directories(mssfem_materials PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_materials PUBLIC mssfem::mesh Eigen3::Eigen PRIVATE mssfem::options)
