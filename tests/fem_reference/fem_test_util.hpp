#pragma once
// Problems shared by the fem_reference tests (no deal.II here).
#include <Eigen/Core>
#include <cmath>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::fem_reference::testing {

/// Paper cantilever: 0.4 x 0.1 x 0.1 m clamped at x = 0 under gravity -y.
inline mesh::Problem cantilever(const mesh::Resolution& res) {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, res));
  p.material = {1000.0, 0.3, 0.0125};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  return p;
}

/// Rest positions of the nodes with x > 0 (not on the clamp).
inline Eigen::MatrixX3d free_nodes(const mesh::Problem& p) {
  Eigen::MatrixX3d pts(p.mesh.num_nodes(), 3);
  int n = 0;
  for (int i = 0; i < p.mesh.num_nodes(); ++i)
    if (p.mesh.nodes(i, 0) > 1e-12) pts.row(n++) = p.mesh.nodes.row(i);
  pts.conservativeResize(n, 3);
  return pts;
}

/// Bar [0,2]x[0,1]x[0,1] (4x2x2 bricks) in uniaxial tension T along x: roller on x = 0 and
/// node-only supports at (0,0,0) (y, z) and (0,1,0) (z). Exact: u = T/E (x, -nu y, -nu z).
inline mesh::Problem tension_bar(double T) {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {2, 1, 1}, {4, 2, 2}));
  p.material = {1000.0, 0.3, 0.0};
  p.sets["x0"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.sets["x1"] = mesh::faces_on_plane(p.mesh, 0, 2.0);
  p.sets["origin"] =
      mesh::nodes_where(p.mesh, [](const Eigen::Vector3d& x) { return x.norm() < 1e-9; });
  p.sets["y_axis_end"] = mesh::nodes_where(p.mesh, [](const Eigen::Vector3d& x) {
    return (x - Eigen::Vector3d(0, 1, 0)).norm() < 1e-9;
  });
  p.dirichlet.push_back({"x0", {true, false, false}, Eigen::Vector3d::Zero()});
  p.dirichlet.push_back({"origin", {false, true, true}, Eigen::Vector3d::Zero()});
  p.dirichlet.push_back({"y_axis_end", {false, false, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"x1", Eigen::Vector3d(T, 0, 0)});
  return p;
}

inline double relative_difference(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) {
  return (a - b).rowwise().norm().maxCoeff() / b.rowwise().norm().maxCoeff();
}

}  // namespace mssfem::fem_reference::testing
