target_sources(mssfem_mss PRIVATE
  springs.cpp
  brick_kernels.cpp
  corrective.cpp
  corrective_laws.cpp
  force_model.cpp
  tangent_assembly.cpp
  springs_volume.cpp
  linearized.cpp)
