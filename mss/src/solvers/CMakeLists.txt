target_sources(mssfem_mss PRIVATE
  modes.cpp
  modal.cpp
  reduced.cpp
  static_solver.cpp
  static_phases.cpp)
