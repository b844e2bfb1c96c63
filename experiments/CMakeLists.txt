# The studies, in four parts: drivers/ (every study and `simulate`), input/ (the parameter files,
# deal.II's ParameterHandler), results/ (CSV and JSON records, result sets, error metrics,
# progress) and render/ (VTK off-screen pictures of `simulate`). One library, so tests can run
# studies at small resolutions; the command line is cli/.
set(_git_cpp ${CMAKE_CURRENT_BINARY_DIR}/git_version.cpp)
add_custom_target(mssfem_git_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DOUT=${_git_cpp} -P ${PROJECT_SOURCE_DIR}/cmake/GitVersion.cmake
  BYPRODUCTS ${_git_cpp}
  COMMENT "Recording the git commit")

find_package(MPI REQUIRED COMPONENTS C)
add_library(mssfem_experiments
  src/drivers/element_studies.cpp
  src/drivers/modal_shapes.cpp
  src/drivers/modal_study.cpp
  src/drivers/poisson.cpp
  src/drivers/simulate.cpp
  src/drivers/simulate_frames.cpp
  src/drivers/specs.cpp
  src/drivers/structural.cpp
  src/drivers/study_table.cpp
  src/drivers/transient_study.cpp
  src/drivers/verification.cpp
  src/drivers/verification_problems.cpp
  src/input/parameter_sections.cpp
  src/input/parameter_text.cpp
  src/input/parameters.cpp
  src/input/simulate_parameters.cpp
  src/render/render.cpp
  src/results/error_metrics.cpp
  src/results/progress.cpp
  src/results/result_set.cpp
  src/results/results.cpp
  src/results/runtime_info.cpp
  ${_git_cpp})
add_library(mssfem::experiments ALIAS mssfem_experiments)
add_dependencies(mssfem_experiments mssfem_git_version)
target_include_directories(mssfem_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                              PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mssfem_experiments
  PUBLIC mssfem::registry mssfem::models mssfem::mss mssfem::fem_reference mssfem::distributed
         mssfem::mesh nlohmann_json::nlohmann_json
  PRIVATE mssfem::options ZLIB::ZLIB MPI::MPI_C ${CMAKE_DL_LIBS}
          VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::RenderingCore VTK::RenderingOpenGL2
          VTK::RenderingFreeType VTK::RenderingAnnotation VTK::InteractionStyle VTK::IOImage
          VTK::FiltersCore)
# input/parameter_sections.cpp uses deal.II's ParameterHandler (base library only; libraries come
# through mssfem::fem_reference).
find_package(deal.II 9.4 REQUIRED HINTS /usr/share/cmake/deal.II)
target_include_directories(mssfem_experiments SYSTEM PRIVATE ${DEAL_II_INCLUDE_DIRS})
