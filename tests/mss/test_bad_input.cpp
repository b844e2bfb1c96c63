// Bad input gives a clear error naming the input: material, bricks, eq. (10)
// stiffness, explicit time step, and Newton failures (NaN, divergence, no convergence).
#include <gtest/gtest.h>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

template <class Err, class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Err& e) {
    return e.what();
  } catch (const std::exception& e) {
    return std::string("WRONG TYPE: ") + e.what();
  }
  return "NO ERROR";
}

bool has(const std::string& s, const std::string& sub) {
  return s.find(sub) != std::string::npos;
}

TEST(BadInput, PoissonRatioYoungModulusDensity) {
  const auto m = block(1, 1, 1, Eigen::Vector3d::Ones());
  for (double nu : {-1.0, -1.5, 0.5, 0.6}) {
    const std::string w = error_of<InputError>([&] {
      make_model(m, mesh::Material{1000.0, nu, 1.0});
    });
    EXPECT_TRUE(has(w, "Poisson's ratio nu") && has(w, "-1 < nu < 0.5")) << w;
    const std::string v = error_of<InputError>([&] {
      make_model(m, mesh::Material{1000.0, nu, 1.0}, ModelOptions{ModelKind::vangelder});
    });
    EXPECT_TRUE(has(v, "Poisson")) << v;
  }
  for (double E : {0.0, -5.0}) {
    const std::string w = error_of<InputError>([&] { make_model(m, mesh::Material{E, 0.3, 1.0}); });
    EXPECT_TRUE(has(w, "Young's modulus E") && has(w, "must be > 0")) << w;
  }
  const std::string r = error_of<InputError>([&] {
    make_model(m, mesh::Material{1000.0, 0.3, -1.0});
  });
  EXPECT_TRUE(has(r, "density rho") && has(r, ">= 0")) << r;
  const std::string t = error_of<InputError>([&] {
    vangelder_springs_2d(Eigen::MatrixX2d::Zero(3, 2), Eigen::MatrixX3i::Zero(0, 3), 1.0, 0.6);
  });
  EXPECT_TRUE(has(t, "nu <= 0.5")) << t;
}

TEST(BadInput, DegenerateAndInvertedBricks) {
  auto m = block(2, 1, 1, Eigen::Vector3d::Ones());
  auto degenerate = m;
  degenerate.sizes(1, 2) = 0.0;
  std::string w = error_of<InputError>([&] { make_model(degenerate, mesh::Material{}); });
  EXPECT_TRUE(has(w, "brick 1") && has(w, "degenerate")) << w;
  auto inverted = m;
  std::swap(inverted.bricks(1, 0), inverted.bricks(1, 1));  // mirrored along x
  w = error_of<InputError>([&] { make_model(inverted, mesh::Material{}); });
  EXPECT_TRUE(has(w, "brick 1") && has(w, "inverted")) << w;
  const std::string t = error_of<InputError>([&] {
    Eigen::MatrixX2d n(3, 2);
    n << 0, 0, 1, 0, 2, 0;  // collinear
    Eigen::MatrixX3i tri(1, 3);
    tri << 0, 1, 2;
    vangelder_springs_2d(n, tri, 1.0, 0.3);
  });
  EXPECT_TRUE(has(t, "triangle 0") && has(t, "degenerate")) << t;
}

TEST(BadInput, NegativeEq10StiffnessNamesBrickAndLimit) {
  // model.md section 5: 1 x 1 x a needs a < 1.54 at nu = 0.3; a 1 x 1 x 3 brick violates it.
  auto m = block(2, 1, 1, Eigen::Vector3d(1, 1, 3));
  const std::string w = error_of<InputError>([&] {
    make_model(m, mesh::Material{1000.0, 0.3, 0.0});
  });
  EXPECT_TRUE(has(w, "brick 0") && has(w, "1 x 1 x 3") && has(w, "along z")) << w;
  EXPECT_TRUE(has(w, "must be < 1.54")) << w;
  EXPECT_NEAR(baudet_max_edge_length(1, 1, 0.1), 1.38, 0.005);
  EXPECT_NEAR(baudet_max_edge_length(1, 1, 0.3), 1.54, 0.005);
  EXPECT_NEAR(baudet_max_edge_length(1, 1, 0.45), 1.65, 0.005);
  // At the limit the stiffness is zero (the root of the eq. 10 numerator).
  const double a = baudet_max_edge_length(1, 1, 0.3);
  EXPECT_NEAR(baudet_brick_stiffness(Eigen::Vector3d(1, 1, a), 1000.0, 0.3).k_edge(2), 0.0, 1e-9);
  // The nu limit, linear in nu: -1/4 for a cube, k_edge = 0 there; below it no size works.
  EXPECT_NEAR(baudet_min_nu(Eigen::Vector3d(1, 1, 1)), -0.25, 1e-15);
  for (const Eigen::Vector3d& L : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 2, 0.5)}) {
    const double nu0 = baudet_min_nu(L);
    EXPECT_NEAR(baudet_brick_stiffness(L, 1000.0, nu0).k_edge.minCoeff(), 0.0, 1e-9);
    EXPECT_GT(baudet_brick_stiffness(L, 1000.0, nu0 + 1e-6).k_edge.minCoeff(), 0.0);
  }
  const std::string cube = error_of<InputError>([&] {
    make_model(block(1, 1, 1, Eigen::Vector3d::Ones()), mesh::Material{1000.0, -0.6, 0.0});
  });
  EXPECT_TRUE(has(cube, "needs nu > -0.25") && !has(cube, "nan")) << cube;
  // The warn policy builds the model anyway.
  ModelOptions mo;
  mo.negative_stiffness = NegativeStiffness::allow;
  EXPECT_NO_THROW(make_model(m, mesh::Material{1000.0, 0.3, 0.0}, mo));
}

TEST(BadInput, ExplicitTimeStepAboveStableIsRefused) {
  const auto m = block(2, 1, 1, Eigen::Vector3d::Ones());
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  const double dt_s = stable_time_step(*model, {});
  EXPECT_GT(dt_s, 0.0);
  DynamicsOptions o;
  o.dt = 1.01 * dt_s;
  o.steps = 10;
  const Eigen::VectorXd f = Eigen::VectorXd::Zero(model->num_dofs());
  for (Integrator in : {Integrator::symplectic_euler, Integrator::velocity_verlet}) {
    o.integrator = in;
    const std::string w =
        error_of<InputError>([&] { simulate(*model, DynamicsProblem::held({}, f), o); });
    EXPECT_TRUE(has(w, "exceeds the stable explicit step")) << w;
  }
  o.allow_unstable = true;
  EXPECT_TRUE(simulate(*model, DynamicsProblem::held({}, f), o).unstable_dt);
  // Zero density: no explicit dynamics.
  auto massless = make_model(m, mesh::Material{1000.0, 0.3, 0.0});
  const std::string w = error_of<InputError>([&] { stable_time_step(*massless, {}); });
  EXPECT_TRUE(has(w, "zero mass")) << w;
}

/// A model whose forces turn NaN away from rest: Newton must report it, not return garbage.
class NanModel final : public ForceModel {
 public:
  explicit NanModel(std::unique_ptr<MassSpringModel> m) : m_(std::move(m)) {}
  int num_nodes() const override { return m_->num_nodes(); }
  const Eigen::VectorXd& rest_positions() const override { return m_->rest_positions(); }
  const Eigen::VectorXd& masses() const override { return m_->masses(); }
  double energy(const Eigen::VectorXd& x) const override { return m_->energy(x); }
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override {
    Eigen::VectorXd f = m_->forces(x);
    if ((x - rest_positions()).norm() > 0)
      f(f.size() - 1) = std::numeric_limits<double>::quiet_NaN();  // a free DOF
    return f;
  }
  SparseMatrix tangent(const Eigen::VectorXd& x) const override { return m_->tangent(x); }
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override {
    return m_->energy_gradient(x);
  }
  SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override {
    return m_->energy_hessian(x);
  }
  bool symmetric_tangent() const override { return true; }

 private:
  std::unique_ptr<MassSpringModel> m_;
};

TEST(BadInput, NewtonNaNDivergenceAndNoConvergenceAreSolverErrors) {
  const auto m = block(2, 2, 2, Eigen::Vector3d::Ones());
  std::map<int, double> bc;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 0) == 0)
      for (int c = 0; c < 3; ++c) bc[3 * n + c] = 0;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 0) == 2) f(3 * n + 2) = -1.0;
  NanModel nan(make_model(m, mesh::Material{1000.0, 0.3, 0.0}));
  std::string w = error_of<SolverError>([&] { solve_static(nan, f, bc); });
  EXPECT_TRUE(has(w, "load step 1/1") && has(w, "NaN")) << w;
  // A load far beyond the structure's strength in compression inverts bricks: reported, with
  // the step, as divergence, stagnation, a collapsed brick or no convergence.
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 0.0});
  Eigen::VectorXd crush = Eigen::VectorXd::Zero(3 * m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 0) == 2) crush(3 * n) = -1e6;
  StaticOptions so;
  so.max_iterations = 30;
  w = error_of<SolverError>([&] { solve_static(*model, crush, bc, so); });
  EXPECT_TRUE(has(w, "solve_static: load step 1/1")) << w;
  // Too few iterations for a nonlinear load: no convergence, with residual and tolerance.
  so.max_iterations = 1;
  w = error_of<SolverError>([&] { solve_static(*model, 50.0 * f, bc, so); });
  EXPECT_TRUE(has(w, "no convergence in 1 iterations")) << w;
}

TEST(BadInput, ExplicitEnergyBlowUpIsStoppedWithStep) {
  // dt above the stable step (allowed on purpose): the energy grows geometrically; the guard
  // stops long before NaN/Inf with the step and the cause.
  const auto m = block(2, 1, 1, Eigen::Vector3d::Ones());
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  std::map<int, double> bc;
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n) {
    if (m.nodes(n, 0) == 0)
      for (int c = 0; c < 3; ++c) bc[3 * n + c] = 0;
    if (m.nodes(n, 0) == 2) f(3 * n + 1) = -1.0;
  }
  DynamicsOptions o;
  o.dt = 1.5 * stable_time_step(*model, {});
  o.allow_unstable = true;
  o.steps = 100000;
  int last = 0;
  o.callback = [&](const DynamicsState& st) {
    last = st.step;
    return true;
  };
  for (Integrator in : {Integrator::symplectic_euler, Integrator::velocity_verlet}) {
    o.integrator = in;
    const std::string w =
        error_of<SolverError>([&] { simulate(*model, DynamicsProblem::held(bc, f), o); });
    EXPECT_TRUE(has(w, "energy blow-up") && has(w, "simulate: step ")) << w;
    EXPECT_FALSE(has(w, "NaN")) << w;
    EXPECT_LT(last, 5000) << w;
  }
  // A stable run of the same problem (from rest, undamped, dt at 0.9 of the bound) passes.
  o.dt = 0;
  o.allow_unstable = false;
  o.steps = 20000;
  o.integrator = Integrator::velocity_verlet;
  EXPECT_NO_THROW(simulate(*model, DynamicsProblem::held(bc, f), o));
  o.integrator = Integrator::symplectic_euler;
  EXPECT_NO_THROW(simulate(*model, DynamicsProblem::held(bc, f), o));
}

}  // namespace
}  // namespace mssfem::mss
