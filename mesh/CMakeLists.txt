add_library(mssfem_mesh
  src/atomic_file.cpp
  src/geometry.cpp
  src/hex_mesh.cpp
  src/mapped_block.cpp
  src/material.cpp
  src/mesh_import.cpp
  src/problem.cpp
  src/skin.cpp
  src/surface.cpp
  src/trilinear.cpp
  src/off_check.cpp
  src/ply_check.cpp
  src/surface_io.cpp
  src/vtk_io.cpp
  src/winding.cpp)
add_library(mssfem::mesh ALIAS mssfem_mesh)
target_include_directories(mssfem_mesh PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(mssfem_mesh
  PUBLIC Eigen3::Eigen
  PRIVATE mssfem::options mssfem::gmsh OpenMP::OpenMP_CXX
          VTK::CommonCore VTK::CommonDataModel VTK::CommonMisc VTK::IOXML VTK::IOLegacy
          VTK::IOGeometry VTK::IOPLY)
