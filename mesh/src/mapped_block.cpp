// Mapped hexahedral blocks (mapped_block.hpp).
#include "mssfem/mesh/mapped_block.hpp"

#include <algorithm>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"

namespace mssfem::mesh {

HexMesh mapped_block(const BlockCorners& X, const std::array<int, 3>& n) {
  for (int d = 0; d < 3; ++d)
    if (n[static_cast<size_t>(d)] < 1)
      throw InputError("mapped block: " + std::to_string(n[static_cast<size_t>(d)]) +
                       " bricks along s" + std::to_string(d + 1) + " (must be >= 1)");
  if (!X.allFinite()) throw InputError("mapped block: a corner point is not finite");
  // The block itself as one brick: det J > 0 at its corners and centre (mesh::validate).
  HexMesh one;
  one.nodes = X;
  one.bricks.resize(1, 8);
  for (int a = 0; a < 8; ++a) one.bricks(0, a) = a;
  try {
    validate(one);
  } catch (const InputError& e) {
    std::string what = e.what();
    const std::string prefix = "mesh: brick 0 ";
    if (what.rfind(prefix, 0) == 0) what = what.substr(prefix.size());
    throw InputError("mapped block: the corner points give a map that " + what);
  }
  return structured_grid(n, [&](int i, int j, int k) {
    return trilinear::point(X,
                            Eigen::Vector3d(double(i) / n[0], double(j) / n[1], double(k) / n[2]));
  });
}

HexMesh structured_grid(const std::array<int, 3>& n,
                        const std::function<Eigen::Vector3d(int, int, int)>& node_position) {
  for (int d = 0; d < 3; ++d)
    if (n[static_cast<size_t>(d)] < 1)
      throw InputError("structured grid: " + std::to_string(n[static_cast<size_t>(d)]) +
                       " bricks along axis " + std::to_string(d + 1) + " (must be >= 1)");
  const int n0 = n[0], n1 = n[1], n2 = n[2];
  HexMesh m;
  m.nodes.resize((n0 + 1) * (n1 + 1) * (n2 + 1), 3);
  for (int k = 0; k <= n2; ++k)
    for (int j = 0; j <= n1; ++j)
      for (int i = 0; i <= n0; ++i)
        m.nodes.row(i + (n0 + 1) * (j + (n1 + 1) * k)) = node_position(i, j, k).transpose();
  m.bricks.resize(n0 * n1 * n2, 8);
  m.ijk.resize(n0 * n1 * n2, 3);
  for (int k = 0; k < n2; ++k)
    for (int j = 0; j < n1; ++j)
      for (int i = 0; i < n0; ++i) {
        const int b = i + n0 * (j + n1 * k);
        m.ijk.row(b) << i, j, k;
        for (int a = 0; a < 8; ++a)
          m.bricks(b, a) = (i + (a & 1)) + (n0 + 1) * ((j + ((a >> 1) & 1)) + (n1 + 1) * (k + ((a >> 2) & 1)));
      }
  assign_box_sizes(m);
  validate(m);
  return m;
}

std::map<std::string, BoundarySet> block_faces(const HexMesh& mesh) {
  if (mesh.ijk.rows() != mesh.num_bricks() || mesh.num_bricks() == 0)
    throw InputError("block faces: the mesh has no grid indices (not a block or grid mesh)");
  const Eigen::RowVector3i hi = mesh.ijk.colwise().maxCoeff();
  std::map<std::string, std::vector<BrickFace>> faces;
  const std::vector<BrickFace> boundary = boundary_faces(mesh);
  for (const BrickFace& f : boundary) {
    const int d = f.axis(), side = f.side();
    const int at = mesh.ijk(f.brick, d);
    if ((side == 0 && at == 0) || (side == 1 && at == hi(d)))
      faces["s" + std::to_string(d + 1) + "=" + std::to_string(side)].push_back(f);
  }
  std::map<std::string, BoundarySet> out;
  for (auto& [name, fs] : faces) out[name] = face_set(mesh, std::move(fs));
  return out;
}

}  // namespace mssfem::mesh
