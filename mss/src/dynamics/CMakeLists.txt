target_sources(mssfem_mss PRIVATE
  simulate.cpp
  moving_body.cpp
  integrators.cpp
  explicit_scheme.cpp
  explicit_lattice.cpp
  symplectic_euler.cpp
  velocity_verlet.cpp
  implicit_newton.cpp
  implicit_euler.cpp
  newmark.cpp
  gershgorin.cpp)
