// The one entry point of the time integrators (mss::simulate): a held Dirichlet map and a moving
// drive are two uses of the same step; the energy balance of the implicit schemes with Rayleigh
// damping; the lattice pass for held DOFs and a constant load; the integrators' keywords.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/linearized.hpp"

namespace mssfem::mss {
namespace {

using testing::block;
using testing::cantilever;

double max_abs(const Eigen::VectorXd& v) {
  return v.cwiseAbs().maxCoeff();
}

// A drive u_D(t) that returns the held values at every t takes the moving drive's path (the
// driven DOFs imposed from the function, the reactions' work summed) and must give the held
// Dirichlet map's steps bit for bit, doing no work: the driven DOFs never move.
TEST(Dynamics, ConstantDriveTakesTheHeldSteps) {
  const mesh::Problem p = cantilever(4, 2, 2, 5.0);
  auto model = make_model(p.mesh, p.material);
  const DynamicsProblem held =
      DynamicsProblem::held(mesh::dirichlet_dofs(p), flatten(mesh::consistent_nodal_loads(p)));
  DynamicsProblem driven = held;
  const Eigen::VectorXd values = held.prescribed.values;
  driven.prescribed.values.resize(0);
  driven.prescribed.displacement = [values](double) { return values; };
  for (const Integrator in : {Integrator::velocity_verlet, Integrator::implicit_euler}) {
    DynamicsOptions o;
    o.integrator = in;
    o.steps = 40;
    o.alpha = 1;
    o.dt = (in == Integrator::velocity_verlet ? 0.9 : 20) * stable_time_step(*model, {});
    const DynamicsResult a = simulate(*model, held, o);
    const DynamicsResult b = simulate(*model, driven, o);
    EXPECT_GT(max_abs(a.x - model->rest_positions()), 1e-3);
    EXPECT_EQ(max_abs(a.x - b.x), 0.0) << kIntegrators.name(in);
    EXPECT_EQ(max_abs(a.v - b.v), 0.0) << kIntegrators.name(in);
    EXPECT_EQ(a.total_energy, b.total_energy) << kIntegrators.name(in);
    EXPECT_EQ(a.dissipated, b.dissipated) << kIntegrators.name(in);
    EXPECT_GT(a.dissipated, 0.0);
    EXPECT_EQ(b.drive_work, 0.0) << kIntegrators.name(in);
  }
}

// Linear springs, constant load, C = alpha M + beta K: the trapezoidal rule keeps
// E = 1/2 v'Mv + 1/2 u'Ku - f'u + dissipated exactly (E_{n+1} - E_n = -dt vm'C vm, vm the
// mean velocity), so only the Newton tolerance remains: at most ~1e-12 of E per step, 2e-10
// over the 200 steps (measured: 1e-14, the linear step being exact after one update). Implicit
// Euler loses energy besides (its numerical damping): E + dissipated falls (measured by a third
// of the peak energy).
TEST(Dynamics, ImplicitSchemesBalanceTheDampedEnergy) {
  const mesh::Problem p = cantilever(4, 2, 2, 5.0);
  LinearizedModel model(*make_model(p.mesh, p.material));
  const DynamicsProblem held =
      DynamicsProblem::held(mesh::dirichlet_dofs(p), flatten(mesh::consistent_nodal_loads(p)));
  for (const Integrator in : {Integrator::newmark, Integrator::implicit_euler}) {
    DynamicsOptions o;
    o.integrator = in;
    o.steps = 200;
    o.dt = 5 * stable_time_step(model, {});
    o.alpha = 0.5;
    o.beta = 2e-3;
    o.newton_rtol = 1e-12;
    double e0 = 0, scale = 0, worst = 0, last = 0;
    o.callback = [&](const DynamicsState& s) {
      if (s.step == 0) e0 = s.total_energy;
      scale = std::max(scale, s.kinetic + s.spring_energy);
      last = s.total_energy + s.dissipated - e0;
      worst = std::max(worst, std::abs(last));
      return true;
    };
    const DynamicsResult r = simulate(model, held, o);
    std::printf("%s: energy balance %.3g of the peak energy %.3g J, dissipated %.3g J\n",
                kIntegrators.name(in), worst / scale, scale, r.dissipated);
    EXPECT_GT(r.dissipated, 0.1 * scale);
    if (in == Integrator::newmark) {
      EXPECT_LT(worst, 1e-9 * scale);
    } else {
      EXPECT_LT(last, -1e-2 * scale);  // numerical damping: a visible share is lost
    }
  }
}

// Held DOFs, a constant load and an initial state through the lattice pass (the transient
// study's use, with DynamicsOptions::lattice_stepper): the same steps as the flat updates to
// round-off, and a callback's stop after the first step is honoured.
TEST(Dynamics, LatticePassWithHeldDofsAndConstantLoad) {
  const mesh::Problem p = cantilever(8, 2, 2, 5.0);
  auto model = make_model(p.mesh, p.material);
  DynamicsProblem held =
      DynamicsProblem::held(mesh::dirichlet_dofs(p), flatten(mesh::consistent_nodal_loads(p)));
  held.v0 = Eigen::VectorXd::Constant(model->num_dofs(), 1e-3);
  DynamicsOptions o;
  o.steps = 500;
  o.alpha = 0.3;
  o.lattice_stepper = true;
  const DynamicsResult a = simulate(*model, held, o);
  o.lattice_stepper = false;
  const DynamicsResult b = simulate(*model, held, o);
  EXPECT_TRUE(a.lattice_stepper);
  EXPECT_FALSE(b.lattice_stepper);
  const double u = max_abs(b.x - model->rest_positions());
  EXPECT_GT(u, 1e-3);
  EXPECT_LT(max_abs(a.x - b.x), 1e-11 * u);
  EXPECT_LT(max_abs(a.v - b.v), 1e-11 * max_abs(b.v));
  ASSERT_EQ(a.total_energy.size(), b.total_energy.size());
  double emax = 0, de = 0;
  for (size_t k = 0; k < b.total_energy.size(); ++k) {
    emax = std::max(emax, std::abs(b.total_energy[k]));
    de = std::max(de, std::abs(a.total_energy[k] - b.total_energy[k]));
  }
  EXPECT_LT(de, 1e-11 * emax);
  EXPECT_NEAR(a.dissipated, b.dissipated, 1e-11 * b.dissipated);
  o.lattice_stepper = true;
  o.callback = [](const DynamicsState& s) { return s.step < 1; };
  EXPECT_EQ(simulate(*model, held, o).steps, 1);
}

TEST(Dynamics, KeywordTables) {
  EXPECT_EQ(kIntegrators.parse("explicit"), Integrator::velocity_verlet);
  EXPECT_STREQ(kIntegrators.name(Integrator::velocity_verlet), "velocity_verlet");
  for (const Integrator in : {Integrator::symplectic_euler, Integrator::velocity_verlet,
                              Integrator::implicit_euler, Integrator::newmark})
    EXPECT_EQ(kIntegrators.parse(kIntegrators.name(in)), in);
  try {
    kIntegrators.parse("rk4");
    FAIL() << "rk4 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("integrator 'rk4' is unknown; expected symplectic_euler"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(kLinearSolvers.parse("auto"), LinearSolver::automatic);
  EXPECT_EQ(kLinearSolvers.parse("multigrid"), LinearSolver::multigrid);
  EXPECT_THROW(kLinearSolvers.parse("lu"), InputError);
}

}  // namespace
}  // namespace mssfem::mss
