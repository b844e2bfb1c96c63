# Study drivers: a library (so tests can run studies at small resolutions) and the `mssfem` tool.
set(_git_cpp ${CMAKE_CURRENT_BINARY_DIR}/git_version.cpp)
add_custom_target(mssfem_git_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${_git_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/GitVersion.cmake
  BYPRODUCTS ${_git_cpp}
  COMMENT "Recording the git commit")

find_package(MPI REQUIRED COMPONENTS C)
add_library(mssfem_experiments
  src/element_studies.cpp
  src/error_metrics.cpp
  src/fem_models.cpp
  src/modal_shapes.cpp
  src/modal_study.cpp
  src/model_list.cpp
  src/parameter_sections.cpp
  src/parameter_text.cpp
  src/parameters.cpp
  src/poisson.cpp
  src/progress.cpp
  src/render.cpp
  src/result_set.cpp
  src/results.cpp
  src/runtime_info.cpp
  src/simulate.cpp
  src/simulate_parameters.cpp
  src/specs.cpp
  src/structural.cpp
  src/transient_study.cpp
  src/verification.cpp
  src/verification_problems.cpp
  ${_git_cpp})
add_library(mssfem::experiments ALIAS mssfem_experiments)
add_dependencies(mssfem_experiments mssfem_git_version)
target_include_directories(mssfem_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_experiments
  PUBLIC mssfem::models mssfem::mss mssfem::fem_reference mssfem::distributed mssfem::mesh nlohmann_json::nlohmann_json
  PRIVATE mssfem::options ZLIB::ZLIB MPI::MPI_C ${CMAKE_DL_LIBS}
          VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle VTK::IOImage
          VTK::FiltersCore)
# parameter_sections.cpp uses deal.II's ParameterHandler (base library only; libraries come through
# mssfem::fem_reference).
find_package(deal.II 9.4 REQUIRED HINTS /usr/share/cmake/deal.II)
target_include_directories(mssfem_experiments SYSTEM PRIVATE ${DEAL_II_INCLUDE_DIRS})

# The command line as a library (the executable and the Python module). `mssfem bench` runs the
# driver in bench/driver (added after this folder; resolved at generation).
add_library(mssfem_cli src/cli.cpp)
add_library(mssfem::cli ALIAS mssfem_cli)
target_link_libraries(mssfem_cli
  PUBLIC mssfem::experiments
  PRIVATE mssfem::bench_driver CLI11::CLI11 mssfem::options)

add_executable(mssfem src/main.cpp)
# `mssfem bench --only distributed` runs bench_distributed (next to mssfem) under mpirun.
add_dependencies(mssfem bench_distributed)
target_link_libraries(mssfem PRIVATE mssfem::cli mssfem::fem_reference mssfem::options)
