// Finite-strain behaviour quoted in model.md: the `applied` rule reproduces the paper's Fig. 7
// tensile errors (section 7), and the `trace` rule's spurious finite-shear stiffening (section 4).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "mss_test_util.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

/// Engineering E_sim / E - 1 at stretch eta / L = target along x, force-controlled (F found by
/// fixed-point iteration on F), symmetry rollers, corrective rule `rule`.
double tensile_E_error(double nu, CorrectiveRule rule, double target) {
  const auto m = block(1, 1, 1, Eigen::Vector3d::Ones());
  const double E = 1000.0;
  ModelOptions mo;
  mo.rule = rule;
  double F = target * E, strain = 0;
  for (int it = 0; it < 30; ++it) {
    auto model = make_model(m, mesh::Material{E, nu, 0.0}, mo);
    if (rule == CorrectiveRule::applied) model->corrective_mutable()->applied(0, 0) = F;
    const Eigen::VectorXd f = testing::face_stress_loads(m, Eigen::Vector3d(F, 0, 0));
    StaticOptions so;
    so.load_steps = 4;
    const StaticResult r = solve_static(*model, f, testing::symmetry_rollers(m), so);
    strain = testing::mean_strains(m, r.displacements)(0);
    if (std::abs(strain / target - 1) < 1e-12) break;
    F *= target / strain;
  }
  EXPECT_NEAR(strain, target, 1e-10);
  return (F / 1.0) / strain / E - 1;
}

TEST(FiniteStrain, AppliedRuleReproducesPaperFig7) {
  // model.md section 7: E error at 10 % stretch +2.8 % (nu 0.3), +2.0 % (0.4), +1.5 % (0.49),
  // quoted to 0.1 %: tolerance 0.05 % (half the last digit).
  EXPECT_NEAR(tensile_E_error(0.3, CorrectiveRule::applied, 0.1), 0.028, 5e-4);
  EXPECT_NEAR(tensile_E_error(0.4, CorrectiveRule::applied, 0.1), 0.020, 5e-4);
  EXPECT_NEAR(tensile_E_error(0.49, CorrectiveRule::applied, 0.1), 0.015, 5e-4);
}

/// G_sim / G - 1 of a unit cube under affine shear u_x = tan(alpha) y, G_sim = tau / tan(alpha).
double shear_G_error(double nu, CorrectiveRule rule, double alpha_deg) {
  const auto m = block(1, 1, 1, Eigen::Vector3d::Ones());
  ModelOptions mo;
  mo.rule = rule;
  auto model = make_model(m, mesh::Material{1000.0, nu, 0.0}, mo);
  const double g = std::tan(alpha_deg * std::numbers::pi / 180);
  Eigen::VectorXd x = model->rest_positions();
  for (int n = 0; n < m.num_nodes(); ++n) x(3 * n) += g * m.nodes(n, 1);
  const Eigen::VectorXd f = model->forces(x);
  double tau = 0;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 1) == 1.0) tau -= f(3 * n);
  return tau / g / (1000.0 / (2 * (1 + nu))) - 1;
}

TEST(FiniteStrain, TraceRuleStiffensFiniteShearDeformationRuleDoesNot) {
  // model.md section 4: `trace` adds a spurious lambda gamma^2 term, +19 % G error at 5 degrees
  // for nu = 0.49 (quoted to 1 %: tolerance 0.5 %).
  const double trace = shear_G_error(0.49, CorrectiveRule::trace, 5.0);
  EXPECT_NEAR(trace, 0.19, 5e-3);
  const double deformation = shear_G_error(0.49, CorrectiveRule::deformation, 5.0);
  EXPECT_LT(std::abs(deformation), 0.02);
  // Infinitesimal shear: both exact.
  EXPECT_NEAR(shear_G_error(0.49, CorrectiveRule::trace, 1e-5), 0.0, 1e-6);
  EXPECT_NEAR(shear_G_error(0.49, CorrectiveRule::deformation, 1e-5), 0.0, 1e-6);
}

}  // namespace
}  // namespace mssfem::mss
