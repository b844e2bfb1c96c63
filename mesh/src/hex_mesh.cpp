#include "mssfem/mesh/hex_mesh.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"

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

namespace {

namespace tl = trilinear;

using FieldFn = tl::FieldFn;

/// The corners of a brick face in face_corners() order, one row each, metres.
tl::FaceCorners face_nodes(const HexMesh& mesh, const BrickFace& f) {
  const auto c = face_corners(f.face);
  tl::FaceCorners X;
  for (int i = 0; i < 4; ++i) X.row(i) = mesh.nodes.row(mesh.bricks(f.brick, c[static_cast<size_t>(i)]));
  return X;
}

}  // namespace

bool is_box_mesh(const HexMesh& mesh) {
  return mesh.sizes.rows() == mesh.bricks.rows() && mesh.bricks.rows() > 0;
}

int first_non_box_brick(const HexMesh& mesh) {
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const Eigen::Matrix<double, 8, 3> X = brick_nodes(mesh, b);
    const Eigen::Vector3d L = (X.row(7) - X.row(0)).transpose();
    if (!L.allFinite() || !(L.minCoeff() > 0)) return b;
    const double tol = 1e-9 * L.maxCoeff();
    for (int a = 1; a < 7; ++a)
      if ((X.row(a) - X.row(0) - tl::corner_s(a).cwiseProduct(L).transpose()).norm() > tol)
        return b;
  }
  return -1;
}

void assign_box_sizes(HexMesh& mesh) {
  if (mesh.num_bricks() == 0 || first_non_box_brick(mesh) >= 0) {
    mesh.sizes.resize(0, 3);
    return;
  }
  mesh.sizes.resize(mesh.num_bricks(), 3);
  for (int b = 0; b < mesh.num_bricks(); ++b)
    mesh.sizes.row(b) = mesh.nodes.row(mesh.bricks(b, 7)) - mesh.nodes.row(mesh.bricks(b, 0));
}

void require_box_mesh(const HexMesh& mesh, const std::string& who) {
  if (is_box_mesh(mesh)) return;
  const int b = first_non_box_brick(mesh);
  std::ostringstream msg;
  msg << who << " takes axis-aligned box bricks only; ";
  if (b >= 0) {
    msg << "brick " << b << " (corner 0 at (" << mesh.nodes.row(mesh.bricks(b, 0)) << ")) is not one";
  } else {
    msg << "the mesh carries no box sizes";
  }
  msg << " (a mapped or distorted brick: use a model that takes general bricks, e.g. fem-q1)";
  throw InputError(msg.str());
}

Eigen::Matrix<double, 8, 3> brick_nodes(const HexMesh& mesh, int b) {
  Eigen::Matrix<double, 8, 3> X;
  for (int a = 0; a < 8; ++a) X.row(a) = mesh.nodes.row(mesh.bricks(b, a));
  return X;
}

Eigen::Matrix<double, 8, 1> brick_load_weights(const HexMesh& mesh, int b) {
  if (is_box_mesh(mesh)) return Eigen::Matrix<double, 8, 1>::Constant(mesh.sizes.row(b).prod() / 8);
  return tl::load_weights(brick_nodes(mesh, b));
}

Eigen::Matrix<double, 8, 3> brick_field_loads(const HexMesh& mesh, int b, const FieldFn& field) {
  return tl::field_loads(brick_nodes(mesh, b), field);
}

Eigen::Matrix<double, 4, 3> face_field_loads(const HexMesh& mesh, const BrickFace& f, const FieldFn& field) {
  return tl::face_field_loads(face_nodes(mesh, f), field);
}

double brick_volume(const HexMesh& mesh, int b) {
  if (is_box_mesh(mesh)) return mesh.sizes.row(b).prod();
  return brick_load_weights(mesh, b).sum();
}

double face_area(const HexMesh& mesh, const BrickFace& f) {
  if (is_box_mesh(mesh)) {
    const int a = f.axis();
    return mesh.sizes(f.brick, (a + 1) % 3) * mesh.sizes(f.brick, (a + 2) % 3);
  }
  return tl::face_load_weights(face_nodes(mesh, f)).sum();
}

Eigen::Vector4d face_load_weights(const HexMesh& mesh, const BrickFace& f) {
  if (is_box_mesh(mesh)) return Eigen::Vector4d::Constant(face_area(mesh, f) / 4);
  return tl::face_load_weights(face_nodes(mesh, f));
}

Eigen::Vector3d face_centroid(const HexMesh& mesh, const BrickFace& f) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int corner : face_corners(f.face)) c += mesh.nodes.row(mesh.bricks(f.brick, corner)).transpose();
  return c / 4.0;
}

std::string trilinear_defect(const Eigen::Matrix<double, 8, 3>& X) {
  double h = 0;
  for (int a = 1; a < 8; ++a) h = std::max(h, (X.row(a) - X.row(0)).norm());
  for (int q = 0; q < 9; ++q) {
    const Eigen::Vector3d s = q < 8 ? tl::corner_s(q) : Eigen::Vector3d::Constant(0.5);
    const double det = tl::jacobian(X, s).determinant();
    if (!(det > 1e-12 * h * h * h)) {
      std::ostringstream msg;
      msg << "has det J = " << det << " <= 0 at "
          << (q < 8 ? "corner " + std::to_string(q) : std::string("its centre"))
          << " (corner 0 at (" << X.row(0)
          << ")): the brick is inverted or degenerate, or its corners are not in the order "
             "a = sx + 2 sy + 4 sz";
      return msg.str();
    }
  }
  return {};
}

void validate(const HexMesh& mesh, bool every_node_used) {
  const int n = mesh.num_nodes();
  if (mesh.num_bricks() == 0) throw InputError("mesh: no bricks");
  if (mesh.sizes.rows() != 0 && mesh.sizes.rows() != mesh.bricks.rows())
    throw InputError("mesh: " + std::to_string(mesh.sizes.rows()) + " brick sizes for " +
                     std::to_string(mesh.bricks.rows()) + " bricks (give one per brick, or none "
                     "for general bricks)");
  if (!mesh.nodes.allFinite()) throw InputError("mesh: non-finite node coordinates");
  const bool box = is_box_mesh(mesh);
  std::vector<char> used(static_cast<size_t>(n), 0);
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    for (int a = 0; a < 8; ++a) {
      const int node = mesh.bricks(b, a);
      if (node < 0 || node >= n)
        throw InputError("mesh: brick " + std::to_string(b) + " corner " + std::to_string(a) +
                         " refers to node " + std::to_string(node) + " (valid 0.." +
                         std::to_string(n - 1) + ")");
      used[static_cast<size_t>(node)] = 1;
    }
    if (!box) {
      // General trilinear brick: det J > 0 at the corners and the centre.
      const std::string defect = trilinear_defect(brick_nodes(mesh, b));
      if (!defect.empty()) throw InputError("mesh: brick " + std::to_string(b) + " " + defect);
      continue;
    }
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
      const Eigen::Vector3d expected = mesh.nodes.row(mesh.bricks(b, 0)).transpose() +
                                       tl::corner_s(a).cwiseProduct(mesh.sizes.row(b).transpose());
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
  for (int i = 0; i < n && every_node_used; ++i)
    if (!used[static_cast<size_t>(i)])
      throw InputError("mesh: node " + std::to_string(i) + " belongs to no brick");
}

}  // namespace mssfem::mesh
