# The mass-spring library, one target in four parts (each sub-folder adds its sources):
#   forces/   the force models and their laws (springs, corrective forces, springs-volume, the
#             per-brick kernels, tangent assembly, the linearised model);
#   lattice/  the brick-lattice fast path (direction-major springs, the structure-of-arrays
#             layout, the explicit stepper, the lattice multigrid);
#   solvers/  static Newton, Dirichlet elimination and sparse solves, natural and zero-energy modes;
#   dynamics/ the time integrators.
# Public headers are include/mssfem/mss/<part>/; private ones sit beside their sources, included
# as "<part>/name.hpp".
add_library(mssfem_mss)
add_library(mssfem::mss ALIAS mssfem_mss)
foreach(part forces lattice solvers dynamics)
  add_subdirectory(src/${part})
endforeach()
target_include_directories(mssfem_mss PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(mssfem_mss
  PUBLIC mssfem::mesh Eigen3::Eigen mssfem::suitesparse OpenMP::OpenMP_CXX
  PRIVATE mssfem::options)
