# The model registry and the models that are neither the MSS core (mss/) nor deal.II
# (fem_reference/): element-local 8-node brick FEM formulations and each model's registry entry.
# Every source file in src/ is part of the target, so a new model is one new file here plus its
# line in registry/src/model_list.cpp.
file(GLOB _models_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(mssfem_models ${_models_sources})
add_library(mssfem::models ALIAS mssfem_models)
target_include_directories(mssfem_models PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_models
  PUBLIC mssfem::mss mssfem::mesh mssfem::materials Eigen3::Eigen nlohmann_json::nlohmann_json
  PRIVATE mssfem::options)
