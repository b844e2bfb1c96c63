#pragma once
// Shared helpers of the mss tests: brick blocks, a tip-loaded cantilever, symmetric
// uniaxial/hydrostatic tests.
#include <Eigen/Core>
#include <map>

#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss::testing {

/// nx x ny x nz bricks of size h from the origin.
inline mesh::HexMesh block(int nx, int ny, int nz, const Eigen::Vector3d& h) {
  const Eigen::Vector3d hi(nx * h.x(), ny * h.y(), nz * h.z());
  return mesh::build_hex_mesh(mesh::box_grid(Eigen::Vector3d::Zero(), hi, {nx, ny, nz}));
}

/// A clamped nx x ny x nz cantilever of unit cubes (E = 1000 Pa, nu = 0.3) with a transverse
/// (z) tip traction of resultant tip_force, N.
inline mesh::Problem cantilever(int nx, int ny, int nz, double tip_force, double rho = 1.0) {
  mesh::Problem p;
  p.mesh = block(nx, ny, nz, Eigen::Vector3d::Ones());
  p.material = mesh::Material{1000.0, 0.3, rho};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.sets["tip"] = mesh::faces_on_plane(p.mesh, 0, static_cast<double>(nx));
  p.dirichlet.push_back(mesh::Dirichlet{"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back(mesh::SurfaceTraction{
      "tip", mesh::traction_for_resultant(p, "tip", Eigen::Vector3d(0, 0, -tip_force))});
  return p;
}

/// Symmetry-plane rollers: u_i = 0 on every node with x_i = 0 (no rigid motion, free lateral
/// contraction; exact for homogeneous deformation).
inline std::map<int, double> symmetry_rollers(const mesh::HexMesh& m) {
  std::map<int, double> d;
  for (int n = 0; n < m.num_nodes(); ++n)
    for (int i = 0; i < 3; ++i)
      if (std::abs(m.nodes(n, i)) < 1e-12) d[3 * n + i] = 0.0;
  return d;
}

/// Consistent nodal forces of a uniform normal stress s(i) on every brick face at x_i = max.
inline Eigen::VectorXd face_stress_loads(const mesh::HexMesh& m, const Eigen::Vector3d& s) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * m.num_nodes());
  const Eigen::Vector3d top = m.nodes.colwise().maxCoeff().transpose();
  for (int b = 0; b < m.num_bricks(); ++b)
    for (int i = 0; i < 3; ++i) {
      const int far = m.bricks(b, 7);
      if (std::abs(m.nodes(far, i) - top(i)) > 1e-12) continue;
      const double area = m.sizes(b, (i + 1) % 3) * m.sizes(b, (i + 2) % 3);
      for (int a = 0; a < 8; ++a)
        if ((a >> i) & 1) f(3 * m.bricks(b, a) + i) += s(i) * area / 4;
    }
  return f;
}

/// Mean engineering strain along each axis: mean u_i over the nodes at x_i = max, / length.
inline Eigen::Vector3d mean_strains(const mesh::HexMesh& m, const Eigen::MatrixX3d& u) {
  const Eigen::Vector3d top = m.nodes.colwise().maxCoeff().transpose();
  Eigen::Vector3d e;
  for (int i = 0; i < 3; ++i) {
    double s = 0;
    int c = 0;
    for (int n = 0; n < m.num_nodes(); ++n)
      if (std::abs(m.nodes(n, i) - top(i)) < 1e-12) {
        s += u(n, i);
        ++c;
      }
    e(i) = s / c / top(i);
  }
  return e;
}

/// Strains of the block under normal face stresses s (symmetry rollers), by solve_static.
inline Eigen::Vector3d strains_under(const mesh::HexMesh& m, const mesh::Material& mat,
                                     CorrectiveRule rule, const Eigen::Vector3d& s) {
  ModelOptions mo;
  mo.rule = rule;
  mo.negative_stiffness = NegativeStiffness::allow;  // nu = -0.3: cube edge springs < 0
  auto model = make_model(m, mat, mo);
  const StaticResult r = solve_static(*model, face_stress_loads(m, s), symmetry_rollers(m));
  return mean_strains(m, r.displacements);
}

}  // namespace mssfem::mss::testing
