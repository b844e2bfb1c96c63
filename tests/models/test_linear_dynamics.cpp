// Time integration of a linear model (models::LinearBrickModel): Newmark average acceleration
// conserves the energy of an undamped linear system exactly, at any step; implicit Euler
// dissipates it; velocity Verlet's error stays bounded below its stable step.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::models {
namespace {

std::string g3(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

mesh::Problem cantilever() {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, {8, 2, 2}));
  p.material = {1000.0, 0.3, 1.0};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  return p;
}

struct Outcome {
  double drift;     // max_k |E_k - E_0| / max_k |E_k - E_0 + W_k| (energy scale: peak strain energy)
  double min_uy;    // lowest tip-region u_y, m
};

Outcome run(mss::Integrator integrator, double dt_factor, int steps) {
  const mesh::Problem p = cantilever();
  LinearBrickModel model(p.mesh, p.material, BrickFormulation::q1i);
  const Eigen::VectorXd f = mss::flatten(mesh::consistent_nodal_loads(p));
  mss::DynamicsOptions o;
  o.integrator = integrator;
  o.steps = steps;
  o.dt = dt_factor * mss::stable_time_step(model, {});
  double scale = 0, min_uy = 0;
  std::vector<double> e;
  o.callback = [&](const mss::DynamicsState& s) {
    scale = std::max(scale, s.spring_energy);
    e.push_back(s.total_energy);
    for (int n = 0; n < model.num_nodes(); ++n)
      min_uy = std::min(min_uy, (*s.x)(3 * n + 1) - model.rest_positions()(3 * n + 1));
    return true;
  };
  // Released from rest, the load applied at t = 0.
  mss::simulate(model, mss::DynamicsProblem::held(mesh::dirichlet_dofs(p), f), o);
  double drift = 0;
  for (double v : e) drift = std::max(drift, std::abs(v - e.front()));
  return {drift / scale, min_uy};
}

TEST(LinearDynamics, NewmarkConservesEnergyAtAnyStep) {
  // Trapezoidal rule on M a + K u = f: the discrete energy 1/2 v'Mv + 1/2 u'Ku - f'u is an exact
  // invariant. The linear model's Newton step is exact to round-off (residual ~1e-14 of the
  // forces), so only round-off remains over 1000 steps, even at 20x the explicit stable step.
  for (double factor : {0.5, 20.0}) {
    const Outcome r = run(mss::Integrator::newmark, factor, 1000);
    RecordProperty("newmark_drift_" + std::to_string(static_cast<int>(factor * 10)), g3(r.drift));
    EXPECT_LT(r.drift, 1e-10) << "dt = " << factor << " x stable";
    EXPECT_LT(r.min_uy, 0.0);
  }
}

TEST(LinearDynamics, ImplicitEulerDissipatesVerletStaysBounded) {
  const Outcome euler = run(mss::Integrator::implicit_euler, 20.0, 1000);
  RecordProperty("euler_drift", g3(euler.drift));
  EXPECT_GT(euler.drift, 1e-2);  // numerical damping: a visible share of the energy is lost
  const Outcome verlet = run(mss::Integrator::velocity_verlet, 0.9, 1000);
  // Verlet's (shadow-Hamiltonian) energy error oscillates, ~(omega_max dt)^2 / 8 at most.
  RecordProperty("verlet_drift", g3(verlet.drift));
  EXPECT_LT(verlet.drift, 0.5);
  EXPECT_GT(verlet.drift, 1e-8);  // not an exact invariant
}

TEST(LinearDynamics, NewmarkNeedsAStepAndIsRefusedForDrivenMotions) {
  const mesh::Problem p = cantilever();
  LinearBrickModel model(p.mesh, p.material, BrickFormulation::q1);
  mss::DynamicsOptions o;
  o.integrator = mss::Integrator::newmark;
  o.steps = 1;
  o.dt = 0;
  const mss::DynamicsProblem held =
      mss::DynamicsProblem::held(mesh::dirichlet_dofs(p), Eigen::VectorXd::Zero(model.num_dofs()));
  EXPECT_THROW(mss::simulate(model, held, o), InputError);
  EXPECT_EQ(mss::kIntegrators.parse("newmark"), mss::Integrator::newmark);
  // A moving drive: Newmark's step has no acceleration of the driven DOFs.
  mss::DynamicsProblem dragged = held;
  dragged.prescribed.values.resize(0);
  dragged.prescribed.displacement = [&](double t) {
    return Eigen::VectorXd::Constant(static_cast<Eigen::Index>(held.prescribed.dofs.size()), t);
  };
  o.dt = 1e-3;
  EXPECT_THROW(mss::simulate(model, dragged, o), InputError);
}

}  // namespace
}  // namespace mssfem::models
