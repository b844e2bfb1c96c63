// The deal.II modal reference (solve_fem_modes, converged_modes): a bar's axial frequencies
// against the 1D closed form at the rate of Rayleigh-Ritz with consistent mass, agreement of
// ARPACK on deal.II's Q1 with Spectra on the Eigen Q1 element (two eigensolvers, two
// assemblies) on a skewed mapped block, and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mapped_block.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/modal.hpp"

namespace mssfem::fem_reference {
namespace {

constexpr double kL = 1.0, kE = 1000.0, kRho = 1.0;

// Bar [0,1]x[0,0.5]x[0,0.5], x = 0 clamped, nu = 0: u = (u(x), 0, 0) is an exact 3D mode, so
// the axial frequencies are the 1D ones f_k = (2k - 1) / (4 L) sqrt(E / rho).
mesh::Problem bar() {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {kL, 0.5, 0.5}, {4, 1, 1}));
  p.material = {kE, 0.0, kRho};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  return p;
}

// The first axial mode's frequency: the lowest mode whose shape at the nodes is > 99.9 % u_x.
double first_axial_frequency(const FemModes& m) {
  for (size_t j = 0; j < m.shapes_at_points.size(); ++j) {
    const Eigen::MatrixX3d& s = m.shapes_at_points[j];
    if (s.col(0).squaredNorm() > 0.999 * s.squaredNorm()) return m.frequency_hz[Eigen::Index(j)];
  }
  return -1;
}

TEST(FemModal, AxialBarConvergesToClosedFormAtRayleighRitzRate) {
  const mesh::Problem p = bar();
  const double f1 = std::sqrt(kE / kRho) / (4 * kL);
  for (int degree : {1, 2}) {
    std::vector<double> err;
    for (int r = 0; r <= 2; ++r) {
      FemOptions o;
      o.degree = degree;
      o.refinements = r;
      const FemModes m = solve_fem_modes(p, o, 12, p.mesh.nodes);
      EXPECT_EQ(m.solver, "arpack-shift-invert/umfpack");
      const double f = first_axial_frequency(m);
      ASSERT_GT(f, 0) << "no axial mode among the 12 lowest, Q" << degree << " r" << r;
      // Consistent mass: Rayleigh-Ritz, the discrete frequency bounds the exact one from above.
      EXPECT_GT(f, f1 * (1 - 1e-12));
      err.push_back((f - f1) / f1);
    }
    // Frequency error O(h^{2p}): observed order 2 (Q1), 4 (Q2) between the two finest meshes.
    const double order = std::log2(err[1] / err[2]);
    EXPECT_NEAR(order, 2.0 * degree, 0.25 * degree) << "Q" << degree << " errors " << err[0]
                                                    << " " << err[1] << " " << err[2];
  }
}

TEST(FemModal, DealiiQ1AgreesWithEigenQ1OnASkewedBlock) {
  mesh::BlockCorners c;
  c << 0, 0, 0, 1.2, 0.1, 0, 0, 0.3, 0, 1.1, 0.45, 0.05, 0, 0.02, 0.35, 1.25, 0.1, 0.3, 0, 0.3,
      0.4, 1.15, 0.5, 0.35;  // corners 0, 2, 4, 6 on x = 0 (the clamp), the rest skewed
  mesh::Problem p;
  p.mesh = mesh::mapped_block(c, {6, 2, 2});
  p.material = {1000.0, 0.3, 2.0};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  ASSERT_FALSE(p.sets["clamp"].faces.empty());
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  FemOptions o;
  o.degree = 1;
  const FemModes ref = solve_fem_modes(p, o, 8, p.mesh.nodes);

  const models::LinearBrickModel q1(p.mesh, p.material, models::BrickFormulation::q1);
  const mss::SparseMatrix M = models::q1_consistent_mass(p.mesh, p.material.rho);
  std::vector<int> fixed;
  for (int n : p.sets["clamp"].nodes)
    for (int r = 0; r < 3; ++r) fixed.push_back(3 * n + r);
  mss::ModalOptions mo;
  mo.modes = 8;
  mo.dense_max_dofs = 0;
  const mss::ModalResult mine = mss::modal_analysis(q1, fixed, mo, &M);
  for (int j = 0; j < 8; ++j) {
    // Same discrete problem, both solved to 1e-10 or better: 1e-8 relative.
    EXPECT_NEAR(mine.frequency_hz(j), ref.frequency_hz(j), 1e-8 * ref.frequency_hz(j)) << j;
    const Eigen::MatrixX3d& s = ref.shapes_at_points[static_cast<size_t>(j)];
    Eigen::VectorXd flat(3 * s.rows());
    for (Eigen::Index n = 0; n < s.rows(); ++n) flat.segment<3>(3 * n) = s.row(n).transpose();
    EXPECT_GT(mss::modal_assurance(flat, mine.shapes.col(j)), 1 - 1e-8) << j;
    // Both M-normalised with the same mass matrix: the shapes agree, not only their direction.
    EXPECT_NEAR(flat.dot(M * flat), 1.0, 1e-8);
  }
  // Row sums of the consistent mass are the lumped masses (rho V / 8 per corner on boxes).
  const Eigen::VectorXd rows = M * Eigen::VectorXd::Ones(M.cols());
  double total = 0;
  for (int b = 0; b < p.mesh.num_bricks(); ++b) total += mesh::brick_volume(p.mesh, b);
  EXPECT_NEAR(rows.sum() / 3, p.material.rho * total, 1e-12 * p.material.rho * total);
}

TEST(FemModal, ConvergedModesAndBadInput) {
  mesh::Problem p = bar();
  ConvergenceOptions co;
  co.steps = {{1, 0}, {2, 0}, {2, 1}, {3, 1}};
  // The torsion mode (3rd) converges slowest (the clamped edges are singular): 1 % is reached at
  // Q3 r1, 0.01 % is not within these steps.
  co.tolerance = 1e-2;
  const ConvergedModes c = converged_modes(p, 4, p.mesh.nodes, co);
  EXPECT_TRUE(c.converged) << c.table_text();
  EXPECT_LT(c.final_change, 1e-2);
  EXPECT_EQ(c.table.size(), 4u);
  EXPECT_EQ(c.modes.frequency_hz.size(), 4);
  EXPECT_EQ(c.modes.degree, 3);
  co.tolerance = 1e-4;
  EXPECT_THROW(converged_modes(p, 4, p.mesh.nodes, co), SolverError);

  FemOptions o;
  p.material.rho = 0;
  try {
    solve_fem_modes(p, o, 4, p.mesh.nodes);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("density rho"), std::string::npos) << e.what();
  }
  p.material.rho = 1;
  EXPECT_THROW(solve_fem_modes(p, o, 0, p.mesh.nodes), InputError);
  // 4x1x1 Q1: 20 nodes, 16 off the clamp -> 48 free DOFs.
  EXPECT_NO_THROW(solve_fem_modes(p, o, 48, p.mesh.nodes));
  EXPECT_THROW(solve_fem_modes(p, o, 49, p.mesh.nodes), InputError);
  Eigen::MatrixX3d outside(1, 3);
  outside << 2.0, 0.1, 0.1;
  EXPECT_THROW(solve_fem_modes(p, o, 2, outside), InputError);
}

}  // namespace
}  // namespace mssfem::fem_reference
