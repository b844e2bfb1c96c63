// The deal.II modal reference (solve_fem_modes, converged_modes, converged_transient): a bar's
// axial frequencies against the 1D closed form at the rate of Rayleigh-Ritz with consistent
// mass, agreement of ARPACK on deal.II's Q1 with Spectra on the Eigen Q1 element (two
// eigensolvers, two assemblies) on a skewed mapped block, its converged transient reference,
// and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mapped_block.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/solvers/modal.hpp"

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
      EXPECT_EQ(m.solver, "arpack-shift-invert/cholmod");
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

// Tip displacement of the 1D bar (clamped at 0, free at L) under a body force b applied at t = 0:
// u(L, t) = b L^2 / (2E) - sum_k 2 b / (E L beta_k^3) (-1)^(k+1) cos(beta_k c t),
// beta_k = (2k - 1) pi / (2L), c = sqrt(E / rho) (modal expansion of u_s = b (L x - x^2/2) / E),
// summed over the first `terms` cosines.
double bar_tip(double b, double t, int terms = 2000) {
  const double c = std::sqrt(kE / kRho);
  double u = b * kL * kL / (2 * kE);
  for (int k = 1; k <= terms; ++k) {
    const double beta = (2 * k - 1) * std::numbers::pi / (2 * kL);
    u -= 2 * b / (kE * kL * beta * beta * beta) * (k % 2 ? 1.0 : -1.0) * std::cos(beta * c * t);
  }
  return u;
}

// Mode acceleration on the bar's lowest modes against the 1D modal series: exact in time, and a
// mode left out keeps its static part, so with the first K axial modes it is the series
// truncated after K cosines; what remains is Q2's spatial error.
TEST(FemModal, ModeAccelerationBarUnderSuddenBodyForce) {
  mesh::Problem p = bar();
  const double b = 1.0;
  p.gravity = Eigen::Vector3d(b / kRho, 0, 0);
  const double T1 = 4 * kL / std::sqrt(kE / kRho), u_static = b * kL * kL / (2 * kE);
  int tip = -1;
  for (int n = 0; n < p.mesh.num_nodes(); ++n)
    if ((p.mesh.nodes.row(n) - Eigen::RowVector3d(kL, 0, 0)).norm() < 1e-12) tip = n;
  ASSERT_GE(tip, 0);
  FemOptions o;
  o.degree = 2;
  o.refinements = 1;
  const FemModes m = solve_fem_modes(p, o, 24, p.mesh.nodes);
  EXPECT_NEAR(m.static_at_points(tip, 0), u_static, 1e-9 * u_static);  // Q2 holds the quadratic
  int axial = 0;  // modes of the 1D bar among the 24: shape at the nodes > 99.9 % u_x
  for (const auto& s : m.shapes_at_points) axial += s.col(0).squaredNorm() > 0.999 * s.squaredNorm();
  ASSERT_GE(axial, 2);
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(401, 0.0, 2 * T1);
  const Eigen::MatrixXd u = mode_acceleration_history(m, t);
  const Eigen::MatrixXd u0 = mode_acceleration_history(m, t, 0);
  double err = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k) {
    err = std::max(err, std::abs(u(k, 3 * tip) - bar_tip(b, t(k), axial)));
    EXPECT_DOUBLE_EQ(u0(k, 3 * tip), m.static_at_points(tip, 0));  // no mode: the static response
  }
  // Measured 1.2e-4 with the 2 axial modes of the 24; the next cosine left out would add
  // 32 / (5^3 pi^3) = 8e-3, so the bound tells a wrong truncation from the spatial error.
  EXPECT_LT(err, 1e-3 * u_static) << axial << " axial modes";
}

TEST(FemModal, TransientBarUnderSuddenBodyForce) {
  mesh::Problem p = bar();
  const double b = 1.0;  // N/m^3 along x, as rho g with g = (1, 0, 0)
  p.gravity = Eigen::Vector3d(b / kRho, 0, 0);
  const double T1 = 4 * kL / std::sqrt(kE / kRho);
  Eigen::MatrixX3d tip(1, 3);
  tip << kL, 0, 0;
  const double u_static = b * kL * kL / (2 * kE);
  std::vector<double> l2;
  for (int r = 0; r <= 1; ++r) {
    FemOptions o;
    o.degree = 2;
    o.refinements = r;
    TransientOptions to;
    to.steps = 200 << r;
    to.dt = T1 / to.steps;  // one period of the first mode
    const FemTransient h = solve_fem_transient(p, o, to, tip);
    ASSERT_EQ(h.time.size(), to.steps + 1);
    double peak = 0, strain_peak = 0, mean = 0, err2 = 0, ref2 = 0;
    for (Eigen::Index k = 0; k < h.time.size(); ++k) {
      const double u = h.u_at_points(k, 0), e = bar_tip(b, h.time(k));
      peak = std::max(peak, u);
      // Trapezoidal time average over the period.
      const double w = (k == 0 || k + 1 == h.time.size()) ? 0.5 : 1.0;
      mean += w * u / to.steps;
      err2 += w * (u - e) * (u - e);
      ref2 += w * e * e;
      strain_peak = std::max(strain_peak, std::abs(h.u_at_points(k, 1)) + std::abs(h.u_at_points(k, 2)));
      EXPECT_NEAR(h.energy(k), 0.0, 1e-10 * b * u_static * 0.125) << "step " << k;
    }
    // nu = 0: no lateral motion at all.
    EXPECT_LT(strain_peak, 1e-10 * u_static);  // round-off only
    // The response oscillates about the static deflection and peaks at twice it (the step
    // load's dynamic amplification): measured within 1.1e-4 / 1.8e-3 of them on the coarse run.
    EXPECT_NEAR(mean, u_static, 1e-3 * u_static) << "r" << r;
    EXPECT_NEAR(peak, 2 * u_static, 5e-3 * u_static) << "r" << r;
    l2.push_back(std::sqrt(err2 / ref2));
  }
  // Halving h and dt together: second order in time (Newmark) and better in space (Q2), so the
  // history's L2 error falls about 4x (measured 1.8e-3 -> 4.2e-4).
  EXPECT_LT(l2[1], 0.35 * l2[0]);
  EXPECT_LT(l2[1], 1e-3);
}

// The transient reference's refinement (converged_transient): the bar's tip history under a
// sudden body force over one period, refined in h, p and modes until the histories of two steps
// and the finest step's n and n/2 modes agree; the reference is the last step's history, which
// stays within the spatial error of the 1D series. Bad steps and times are refused.
TEST(FemModal, ConvergedTransientBarUnderSuddenBodyForce) {
  mesh::Problem p = bar();
  const double b = 1.0;
  p.gravity = Eigen::Vector3d(b / kRho, 0, 0);
  const double T1 = 4 * kL / std::sqrt(kE / kRho), u_static = b * kL * kL / (2 * kE);
  Eigen::MatrixX3d tip(1, 3);
  tip << kL, 0, 0;
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(101, 0.0, T1);
  const std::vector<TransientStep> steps = {{1, 0, 8}, {2, 0, 24}, {2, 1, 48}, {3, 1, 96}};
  const double tolerance = 1e-2;
  const ConvergedTransient c = converged_transient(p, tip, t, steps, tolerance);
  ASSERT_TRUE(c.converged) << c.table_text();
  // Measured changes 3.2e-2 (Q2 r0 from Q1 r0) and 4.4e-3 (Q2 r1), truncation 4.1e-3 at Q2 r1:
  // the loop stops at the third step, the first within the tolerance.
  ASSERT_EQ(c.table.size(), 3u) << c.table_text();
  const TransientConvergenceRow& last = c.table.back();
  EXPECT_EQ(c.table.front().change, -1);  // nothing to compare the first step with
  EXPECT_LT(last.change, tolerance);
  EXPECT_LT(last.truncation, tolerance);
  EXPECT_EQ(c.final_change, last.change);
  EXPECT_EQ(c.final_truncation, last.truncation);
  EXPECT_EQ(c.history.degree, last.step.degree);
  EXPECT_EQ(c.modes.omega2.size(), last.step.modes);
  // The reference is the finest step's modes' history, bit for bit.
  EXPECT_EQ(c.history.u_at_points, mode_acceleration_history(c.modes, t));
  double err = 0;
  for (Eigen::Index k = 0; k < t.size(); ++k)
    err = std::max(err, std::abs(c.history.u_at_points(k, 0) - bar_tip(b, t(k))));
  // Measured 5.5e-3 u_static: the cosines of the axial modes above the 48th, left out (the
  // series' terms k >= 4, 4 / beta_k^3 = 6e-3 u_static together); leaving out the third as well
  // (8e-3) would exceed the bound.
  EXPECT_LT(err, 1e-2 * u_static) << c.table_text();

  EXPECT_THROW(converged_transient(p, tip, t, {}, tolerance), InputError);
  EXPECT_THROW(converged_transient(p, tip, t, steps, 0.0), InputError);
  EXPECT_THROW(converged_transient(p, tip, t, {{2, 0, 1}}, tolerance), InputError);  // n/2 = 0
  EXPECT_THROW(converged_transient(p, tip, t.reverse(), steps, tolerance), InputError);
  // Not converged within the steps: the table in a SolverError, or flagged.
  EXPECT_THROW(converged_transient(p, tip, t, {steps.front()}, tolerance), SolverError);
  EXPECT_FALSE(converged_transient(p, tip, t, {steps.front()}, tolerance, false).converged);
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
  TransientOptions to;
  to.steps = 4;
  EXPECT_THROW(solve_fem_transient(p, o, to, p.mesh.nodes), InputError);  // dt = 0
  to.dt = 1e-3;
  EXPECT_NO_THROW(solve_fem_transient(p, o, to, p.mesh.nodes));
  p.dirichlet.front().value = Eigen::Vector3d(1e-3, 0, 0);
  EXPECT_THROW(solve_fem_transient(p, o, to, p.mesh.nodes), InputError);
}

}  // namespace
}  // namespace mssfem::fem_reference
