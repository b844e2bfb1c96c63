#pragma once
// VTK XML output (.vtu, and .pvd series) of brick meshes with point and cell fields, for
// ParaView. All files are written to a temporary name and renamed into place.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "mssfem/mesh/hex_mesh.hpp"

namespace mssfem::mesh {

/// Named fields: each #N (points) or #B (cells) by C matrix, C = 1 or 3 components.
using Fields = std::map<std::string, Eigen::MatrixXd>;

/// Writes the mesh (rest positions, or positions if given as #N by 3) with fields.
void write_vtu(const std::string& path, const HexMesh& mesh, const Fields& point_fields,
               const Fields& cell_fields = {}, const Eigen::MatrixX3d* positions = nullptr);

/// What read_vtu returns (for tests and post-processing).
struct VtuData {
  Eigen::MatrixX3d points;
  Eigen::MatrixXi cells;  ///< #C by 8 VTK hexahedron connectivity, converted back to a order
  Fields point_fields;
  Fields cell_fields;
};
VtuData read_vtu(const std::string& path);

/// Writes a ParaView collection of (time, file) entries; files relative to the .pvd.
void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& steps);

}  // namespace mssfem::mesh
