#pragma once
// Text writers of hexahedral meshes with tagged boundary quads, for the mesh-import tests: legacy
// VTK (ASCII) and Gmsh MSH 2.2 (ASCII). Hexahedra in VTK / Gmsh vertex order (kVtkHexCorner).
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::mesh::test {

/// A boundary quad: a brick face and the integer id of its set.
struct TaggedFace {
  BrickFace face;
  int id = 0;
};

/// The faces of a set, tagged with one id.
inline std::vector<TaggedFace> tagged(const BoundarySet& s, int id) {
  std::vector<TaggedFace> out;
  for (const BrickFace& f : s.faces) out.push_back({f, id});
  return out;
}

inline std::vector<int> hex_vertices(const HexMesh& m, int b) {
  std::vector<int> v(8);
  for (size_t k = 0; k < 8; ++k) v[k] = m.bricks(b, kVtkHexCorner[k]);
  return v;
}

inline std::vector<int> quad_vertices(const HexMesh& m, const BrickFace& f) {
  std::vector<int> v;
  for (int c : face_corners(f.face)) v.push_back(m.bricks(f.brick, c));
  return v;
}

/// Legacy VTK: the hexahedra, then the quads with a cell-data array "set" (0 on hexahedra).
inline void write_legacy_vtk(const std::string& path, const HexMesh& m,
                             const std::vector<TaggedFace>& quads) {
  std::ofstream out(path);
  out.precision(17);
  out << "# vtk DataFile Version 3.0\nmesh\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS "
      << m.num_nodes() << " double\n";
  for (int i = 0; i < m.num_nodes(); ++i)
    out << m.nodes(i, 0) << " " << m.nodes(i, 1) << " " << m.nodes(i, 2) << "\n";
  const size_t cells = static_cast<size_t>(m.num_bricks()) + quads.size();
  out << "CELLS " << cells << " " << 9 * m.num_bricks() + 5 * quads.size() << "\n";
  for (int b = 0; b < m.num_bricks(); ++b) {
    out << 8;
    for (int v : hex_vertices(m, b)) out << " " << v;
    out << "\n";
  }
  for (const auto& q : quads) {
    out << 4;
    for (int v : quad_vertices(m, q.face)) out << " " << v;
    out << "\n";
  }
  out << "CELL_TYPES " << cells << "\n";
  for (int b = 0; b < m.num_bricks(); ++b) out << "12\n";
  for (size_t q = 0; q < quads.size(); ++q) out << "9\n";
  out << "CELL_DATA " << cells << "\nSCALARS set int 1\nLOOKUP_TABLE default\n";
  for (int b = 0; b < m.num_bricks(); ++b) out << "0\n";
  for (const auto& q : quads) out << q.id << "\n";
}

/// Gmsh MSH 2.2: physical names (dimension 2), a point element on node 1, the hexahedra (physical
/// volume 100) and the quads (physical surface id, elementary entity id).
inline void write_msh22(const std::string& path, const HexMesh& m,
                        const std::vector<TaggedFace>& quads,
                        const std::map<int, std::string>& names) {
  std::ofstream out(path);
  out.precision(17);
  out << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
  if (!names.empty()) {
    out << "$PhysicalNames\n" << names.size() << "\n";
    for (const auto& [id, name] : names) out << "2 " << id << " \"" << name << "\"\n";
    out << "$EndPhysicalNames\n";
  }
  out << "$Nodes\n" << m.num_nodes() << "\n";
  for (int i = 0; i < m.num_nodes(); ++i)
    out << i + 1 << " " << m.nodes(i, 0) << " " << m.nodes(i, 1) << " " << m.nodes(i, 2) << "\n";
  out << "$EndNodes\n$Elements\n" << 1 + m.num_bricks() + static_cast<int>(quads.size()) << "\n";
  int e = 1;
  out << e++ << " 15 2 0 1 1\n";
  for (int b = 0; b < m.num_bricks(); ++b) {
    out << e++ << " 5 2 100 1";
    for (int v : hex_vertices(m, b)) out << " " << v + 1;
    out << "\n";
  }
  for (const auto& q : quads) {
    out << e++ << " 3 2 " << q.id << " " << q.id;
    for (int v : quad_vertices(m, q.face)) out << " " << v + 1;
    out << "\n";
  }
  out << "$EndElements\n";
}

}  // namespace mssfem::mesh::test
