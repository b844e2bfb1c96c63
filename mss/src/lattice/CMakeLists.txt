target_sources(mssfem_mss PRIVATE
  lattice_springs.cpp
  lattice_soa.cpp
  lattice_soa_layout.cpp
  node_lattice.cpp
  explicit_stepper.cpp
  multigrid.cpp)
# The lattice sweep's square roots vectorise only without errno (never read in this project).
set_source_files_properties(lattice_springs.cpp lattice_soa.cpp TARGET_DIRECTORY mssfem_mss PROPERTIES COMPILE_OPTIONS -fno-math-errno)
