# Third-party dependencies, all from Debian 12 packages (see scripts/setup).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)

# SuiteSparse 5.12 ships no CMake config: headers live in include/suitesparse.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
set(_ss_libs cholmod umfpack amd colamd camd ccolamd suitesparseconfig)
set(SUITESPARSE_LIBRARIES "")
foreach(_lib IN LISTS _ss_libs)
  find_library(SUITESPARSE_${_lib}_LIBRARY ${_lib} REQUIRED)
  list(APPEND SUITESPARSE_LIBRARIES ${SUITESPARSE_${_lib}_LIBRARY})
endforeach()
add_library(mssfem_suitesparse INTERFACE)
add_library(mssfem::suitesparse ALIAS mssfem_suitesparse)
target_include_directories(mssfem_suitesparse SYSTEM INTERFACE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(mssfem_suitesparse INTERFACE ${SUITESPARSE_LIBRARIES})

find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel CommonMisc IOXML IOLegacy IOGeometry
  IOPLY RenderingCore RenderingOpenGL2 RenderingFreeType RenderingAnnotation InteractionStyle IOImage
  FiltersCore)

# Gmsh's C++ API (libgmsh-dev, for reading .msh files) ships no CMake config either.
find_path(GMSH_INCLUDE_DIR gmsh.h REQUIRED)
find_library(GMSH_LIBRARY gmsh REQUIRED)
add_library(mssfem_gmsh INTERFACE)
add_library(mssfem::gmsh ALIAS mssfem_gmsh)
target_include_directories(mssfem_gmsh SYSTEM INTERFACE ${GMSH_INCLUDE_DIR})
target_link_libraries(mssfem_gmsh INTERFACE ${GMSH_LIBRARY})

find_package(GTest REQUIRED)
find_package(benchmark QUIET)

find_package(CLI11 2.1 REQUIRED CONFIG)
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(ZLIB REQUIRED)  # CRC-32 of result files (zlib1g-dev)
