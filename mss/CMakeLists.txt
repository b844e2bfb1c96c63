add_library(mssfem_mss
  src/springs.cpp
  src/brick_kernels.cpp
  src/corrective.cpp
  src/corrective_laws.cpp
  src/force_model.cpp
  src/tangent_assembly.cpp
  src/lattice_springs.cpp
  src/lattice_soa.cpp
  src/lattice_soa_layout.cpp
  src/node_lattice.cpp
  src/explicit_stepper.cpp
  src/modes.cpp
  src/modal.cpp
  src/linearized.cpp
  src/reduced.cpp
  src/multigrid.cpp
  src/static_solver.cpp
  src/static_phases.cpp
  src/dynamics.cpp
  src/driven_dynamics.cpp
  src/springs_volume.cpp)
add_library(mssfem::mss ALIAS mssfem_mss)
target_include_directories(mssfem_mss PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_mss
  PUBLIC mssfem::mesh Eigen3::Eigen mssfem::suitesparse OpenMP::OpenMP_CXX
  PRIVATE mssfem::options)
# The lattice sweep's square roots vectorise only without errno (never read in this project).
set_source_files_properties(src/lattice_springs.cpp src/lattice_soa.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
