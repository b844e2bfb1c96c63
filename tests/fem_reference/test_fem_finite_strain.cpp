// The finite-strain reference against closed forms and the linear reference: homogeneous
// uniaxial stretch (both laws), quadratic Newton convergence (a consistent tangent), the
// small-load limit, objectivity under a 90 degree rotation, nested iteration's transfer between
// levels, and a load no increment can carry.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include "fem_test_util.hpp"
#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::fem_reference {
namespace {

using materials::HyperelasticLaw;

TEST(FemFiniteStrain, UniaxialStretchMatchesClosedForms) {
  // Dead nominal traction P(1.2) of the closed form on the tension bar (rollers): the solution is
  // homogeneous, F = diag(1.2, l2, l2), which Q1 represents exactly; Newton stops at 1e-12 of
  // the force scale, so the nodal displacements agree to ~1e-11 (tolerance 1e-8 of max |u|).
  for (auto law : {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean}) {
    const auto st = materials::uniaxial_stress(law, 1000, 0.3, 1.2);
    mesh::Problem p = testing::tension_bar(st.nominal_stress);
    FiniteStrainOptions fs;
    fs.law = law;
    fs.newton_rtol = 1e-12;
    const FiniteStrainSolution s = solve_fem_finite_strain(p, FemOptions{}, fs, p.mesh.nodes);
    Eigen::MatrixX3d exact = p.mesh.nodes;
    exact.col(0) *= 0.2;
    exact.col(1) *= st.lateral_stretch - 1;
    exact.col(2) *= st.lateral_stretch - 1;
    EXPECT_LT(testing::relative_difference(s.fem.u_at_points, exact), 1e-8) << law_name(law);
    EXPECT_EQ(s.law, law_name(law));
    EXPECT_NEAR(s.min_J, 1.2 * st.lateral_stretch * st.lateral_stretch, 1e-10);
  }
}

TEST(FemFiniteStrain, NewtonConvergesQuadratically) {
  // The cantilever at 160x the study's load (tip deflection ~20 % of the length): with the
  // consistent tangent, the last increment's relative residuals fall quadratically once below
  // 1e-2 (r_{k+1} <= 10 r_k^2); an inconsistent tangent converges linearly and fails this.
  mesh::Problem p = testing::cantilever({8, 2, 2});
  p.material.rho = 2.0;
  for (auto law : {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean}) {
    FiniteStrainOptions fs;
    fs.law = law;
    fs.newton_rtol = 1e-13;
    const FiniteStrainSolution s = solve_fem_finite_strain(p, FemOptions{}, fs, p.mesh.nodes);
    const auto& r = s.last_residuals;
    ASSERT_GE(r.size(), 3u);
    int quadratic_steps = 0;
    for (size_t k = 0; k + 1 < r.size(); ++k)
      if (r[k] < 1e-2 && r[k + 1] > 1e-15) {
        EXPECT_LE(r[k + 1], 10 * r[k] * r[k]) << law_name(law) << " iteration " << k;
        ++quadratic_steps;
      }
    EXPECT_GE(quadratic_steps, 1) << law_name(law);
    // The tip deflects by about 20 % of the 0.4 m length.
    const double tip = -s.fem.u_at_points.col(1).minCoeff();
    EXPECT_GT(tip, 0.05);
    EXPECT_LT(tip, 0.12);
  }
}

TEST(FemFiniteStrain, NestedIterationStartsFromTheCoarserLevel) {
  // The large-load cantilever. (a) Restarting from the level's own solution transfers it
  // exactly: Newton has nothing left to do (0 iterations) and the sampled field is the same to
  // round-off. (b) The Q3 r1 level from the Q2 r0 solution converges in one full-load increment
  // to the solution of the load stepping from u = 0 (the same equilibrium: both stop at 1e-12 of
  // the force scale, so they agree to ~1e-10 of max |u|; tolerance 1e-8), in fewer iterations.
  mesh::Problem p = testing::cantilever({4, 1, 1});
  p.material.rho = 2.0;
  FiniteStrainOptions fs;
  fs.newton_rtol = 1e-12;
  fs.keep_field = true;
  FemOptions q2;
  q2.degree = 2;
  const FiniteStrainSolution coarse = solve_fem_finite_strain(p, q2, fs, p.mesh.nodes);
  ASSERT_TRUE(coarse.field);
  EXPECT_EQ(coarse.field->degree, 2);
  EXPECT_FALSE(coarse.from_initial_guess);

  FiniteStrainOptions again = fs;
  again.initial_guess = coarse.field;
  const FiniteStrainSolution same = solve_fem_finite_strain(p, q2, again, p.mesh.nodes);
  EXPECT_TRUE(same.from_initial_guess);
  EXPECT_EQ(same.newton_iterations, 0);
  EXPECT_LT(testing::relative_difference(same.fem.u_at_points, coarse.fem.u_at_points), 1e-12);

  FemOptions q3 = q2;
  q3.degree = 3;
  q3.refinements = 1;
  FiniteStrainOptions plain = fs;
  plain.keep_field = false;
  const FiniteStrainSolution stepped = solve_fem_finite_strain(p, q3, plain, p.mesh.nodes);
  FiniteStrainOptions nested = plain;
  nested.initial_guess = coarse.field;
  const FiniteStrainSolution fine = solve_fem_finite_strain(p, q3, nested, p.mesh.nodes);
  EXPECT_TRUE(fine.from_initial_guess);
  EXPECT_EQ(fine.steps.size(), 1u);
  // From a guess in Newton's basin the convergence is quadratic from the first step: 4
  // iterations to 1e-12 (measured; relative residuals 0.51, 2e-2, 2e-5, 6e-11, 2e-13), against
  // 18 for the four increments from u = 0. A wrong transfer starts at ~1 and needs ~10.
  EXPECT_LE(fine.newton_iterations, 6);
  EXPECT_LT(fine.newton_iterations, stepped.newton_iterations);
  ASSERT_FALSE(fine.last_residuals.empty());
  EXPECT_LT(fine.last_residuals.front(), 0.8);
  EXPECT_LT(testing::relative_difference(fine.fem.u_at_points, stepped.fem.u_at_points), 1e-8);
}

TEST(FemFiniteStrain, SmallLoadEqualsLinearReference) {
  // At 1e-6 of the cantilever study's load the nonlinear terms are ~1e-6 of the linear ones:
  // both laws agree with solve_fem to 1e-5 of max |u| (Q2, the same mesh).
  mesh::Problem p = testing::cantilever({8, 2, 2});
  p.material.rho *= 1e-6;
  FemOptions o;
  o.degree = 2;
  const FemSolution lin = solve_fem(p, o, p.mesh.nodes);
  for (auto law : {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean}) {
    FiniteStrainOptions fs;
    fs.law = law;
    fs.load_steps = 1;
    const FiniteStrainSolution s = solve_fem_finite_strain(p, o, fs, p.mesh.nodes);
    EXPECT_LT(testing::relative_difference(s.fem.u_at_points, lin.u_at_points), 1e-5)
        << law_name(law);
    EXPECT_LE(s.newton_iterations, 3);  // essentially a linear problem
  }
}

TEST(FemFiniteStrain, RigidRotationIsStressFree) {
  // The x = 0 face turned by 90 degrees about z, nothing else loaded: the equilibrium is the
  // rigid rotation of the whole body (objectivity: zero residual there), to Newton's tolerance.
  mesh::Problem p = testing::cantilever({4, 1, 1});
  p.gravity.reset();
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.dirichlet[0].field = [R](const Eigen::Vector3d& X) -> Eigen::Vector3d { return R * X - X; };
  for (auto law : {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean}) {
    FiniteStrainOptions fs;
    fs.law = law;
    const FiniteStrainSolution s = solve_fem_finite_strain(p, FemOptions{}, fs, p.mesh.nodes);
    Eigen::MatrixX3d exact = p.mesh.nodes * R.transpose() - p.mesh.nodes;
    EXPECT_LT(testing::relative_difference(s.fem.u_at_points, exact), 1e-9) << law_name(law);
    EXPECT_NEAR(s.min_J, 1.0, 1e-9);
  }
}

TEST(FemFiniteStrain, LoadThatInvertsElementsIsAClearError) {
  // The free end of the tension bar pushed 2.5 m towards the fixed end of a 2 m bar: no
  // admissible state exists past a load factor of 0.8. The error names the load factor and the
  // inverted brick, and no .vtu is written.
  mesh::Problem p = testing::tension_bar(0);
  p.tractions.clear();
  p.dirichlet.push_back({"x1", {true, false, false}, Eigen::Vector3d(-2.5, 0, 0)});
  const std::string vtu = ::testing::TempDir() + "/mssfem_inverted.vtu";
  std::filesystem::remove(vtu);
  FiniteStrainOptions fs;
  fs.max_halvings = 6;
  try {
    solve_fem_finite_strain(p, FemOptions{}, fs, p.mesh.nodes, vtu);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("load factor"), std::string::npos) << m;
    EXPECT_NE(m.find("brick"), std::string::npos) << m;
    EXPECT_NE(m.find("det F"), std::string::npos) << m;
  }
  EXPECT_FALSE(std::filesystem::exists(vtu));
  EXPECT_FALSE(std::filesystem::exists(vtu + ".tmp"));
  // Bad finite-strain options are refused by name.
  fs.load_steps = 0;
  EXPECT_THROW(solve_fem_finite_strain(p, FemOptions{}, fs, p.mesh.nodes), InputError);
}

}  // namespace
}  // namespace mssfem::fem_reference
