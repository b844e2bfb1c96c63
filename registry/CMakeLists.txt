# The registry of every model the studies compare: the built-in list (model_list.cpp), in the order
# studies run them, and the entries of the deal.II finite elements (fem_models.cpp). The entries of
# the models without deal.II live in models/.
add_library(mssfem_registry src/model_list.cpp src/fem_models.cpp)
add_library(mssfem::registry ALIAS mssfem_registry)
target_include_directories(mssfem_registry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_registry
  PUBLIC mssfem::models
  PRIVATE mssfem::fem_reference mssfem::mesh mssfem::options)
