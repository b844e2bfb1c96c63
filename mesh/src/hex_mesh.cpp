#include "mssfem/mesh/hex_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mesh {

std::array<int, 4> face_corners(int face) {
  // Corner a = sx + 2 sy + 4 sz; ordered counter-clockwise seen from outside the brick.
  static constexpr std::array<std::array<int, 4>, 6> table = {{
      {0, 4, 6, 2},  // x = 0
      {1, 3, 7, 5},  // x = 1
      {0, 1, 5, 4},  // y = 0
      {2, 6, 7, 3},  // y = 1
      {0, 2, 3, 1},  // z = 0
      {4, 5, 7, 6},  // z = 1
  }};
  return table.at(static_cast<size_t>(face));
}

std::vector<BrickFace> boundary_faces(const HexMesh& mesh) {
  std::map<std::array<int, 4>, std::vector<BrickFace>> by_nodes;
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    for (int f = 0; f < 6; ++f) {
      std::array<int, 4> key;
      const auto c = face_corners(f);
      for (int i = 0; i < 4; ++i) key[static_cast<size_t>(i)] = mesh.bricks(b, c[static_cast<size_t>(i)]);
      std::sort(key.begin(), key.end());
      by_nodes[key].push_back({b, f});
    }
  }
  std::vector<BrickFace> out;
  for (const auto& [key, faces] : by_nodes)
    if (faces.size() == 1) out.push_back(faces.front());
  std::sort(out.begin(), out.end());
  return out;
}

double face_area(const HexMesh& mesh, const BrickFace& f) {
  const int a = f.axis();
  return mesh.sizes(f.brick, (a + 1) % 3) * mesh.sizes(f.brick, (a + 2) % 3);
}

Eigen::Vector3d face_centroid(const HexMesh& mesh, const BrickFace& f) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int corner : face_corners(f.face)) c += mesh.nodes.row(mesh.bricks(f.brick, corner)).transpose();
  return c / 4.0;
}

void validate(const HexMesh& mesh) {
  const int n = mesh.num_nodes();
  if (mesh.num_bricks() == 0) throw InputError("mesh: no bricks");
  if (mesh.sizes.rows() != mesh.bricks.rows())
    throw InputError("mesh: " + std::to_string(mesh.sizes.rows()) + " brick sizes for " +
                     std::to_string(mesh.bricks.rows()) + " bricks");
  if (!mesh.nodes.allFinite()) throw InputError("mesh: non-finite node coordinates");
  std::vector<char> used(static_cast<size_t>(n), 0);
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    for (int d = 0; d < 3; ++d) {
      const double L = mesh.sizes(b, d);
      if (!(L > 0.0) || !std::isfinite(L)) {
        std::ostringstream msg;
        msg << "mesh: brick " << b << " has size " << L << " along axis " << "xyz"[d]
            << " (must be > 0: degenerate or inverted brick)";
        throw InputError(msg.str());
      }
    }
    for (int a = 0; a < 8; ++a) {
      const int node = mesh.bricks(b, a);
      if (node < 0 || node >= n)
        throw InputError("mesh: brick " + std::to_string(b) + " corner " + std::to_string(a) +
                         " refers to node " + std::to_string(node) + " (valid 0.." +
                         std::to_string(n - 1) + ")");
      used[static_cast<size_t>(node)] = 1;
      const Eigen::Vector3d s(a & 1, (a >> 1) & 1, (a >> 2) & 1);
      const Eigen::Vector3d expected = mesh.nodes.row(mesh.bricks(b, 0)).transpose() +
                                       s.cwiseProduct(mesh.sizes.row(b).transpose());
      const double tol = 1e-9 * mesh.sizes.row(b).maxCoeff();
      if ((mesh.nodes.row(node).transpose() - expected).norm() > tol) {
        std::ostringstream msg;
        msg << "mesh: brick " << b << " corner " << a << " (node " << node
            << ") is not at its axis-aligned rest position: the brick is inverted, "
               "degenerate or its corners are not in the order a = sx + 2 sy + 4 sz";
        throw InputError(msg.str());
      }
    }
  }
  for (int i = 0; i < n; ++i)
    if (!used[static_cast<size_t>(i)])
      throw InputError("mesh: node " + std::to_string(i) + " belongs to no brick");
}

}  // namespace mssfem::mesh
