target_sources(mssfem_mss PRIVATE
  dynamics.cpp
  driven_dynamics.cpp)
