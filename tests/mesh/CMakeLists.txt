mssfem_add_test(test_mesh
  SOURCES test_geometry.cpp test_problem.cpp test_surface.cpp test_vtk_io.cpp
          test_voxelize.cpp test_mapped_block.cpp test_mesh_import.cpp test_write_errors.cpp
          test_trilinear.cpp test_material.cpp
  LIBS mssfem::mesh OpenMP::OpenMP_CXX mssfem::gmsh
       VTK::CommonCore VTK::CommonDataModel VTK::IOXML
  LABELS unit)
