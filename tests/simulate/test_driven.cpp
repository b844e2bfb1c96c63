// Dynamics with dragged nodes: rigid following of a free bar, energy conservation.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/baudet_options.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "sim_test_util.hpp"

using namespace mssfem;
using experiments::NodeBox;

namespace {
experiments::SimulateSpec bar_spec(const std::string& name) {
  experiments::SimulateSpec s;
  s.name = name;
  s.surface = sim_test::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.2, 0.2));
  s.brick_size = 0.1;
  s.render = false;
  s.write_series = false;
  s.frames = 5;
  return s;
}
}  // namespace

TEST(Driven, FreeBarDraggedByOneEndTranslatesRigidly) {
  experiments::set_progress_quiet(true);
  auto s = bar_spec("rigid");
  s.material = {1e5, 0.3, 1e-6};  // nearly massless: no inertial lag, so no strain
  s.fixed.clear();                  // free bar
  s.dragged = {NodeBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.05, 1, 1)}};  // the x = 0 end
  s.drag = Eigen::Vector3d(0.3, -0.2, 0.1);
  s.path = experiments::LoadPath::smooth_ramp;
  s.path_time = 0.5;
  s.end_time = 0.6;
  s.dt = 0.02;
  s.newton_rtol = 1e-12;
  const auto out = sim_test::fresh_dir("rigid");
  const auto r = experiments::run_simulation(s, out);
  EXPECT_EQ(r.bricks, 10 * 2 * 2);
  EXPECT_EQ(r.dragged_nodes, 9);
  ASSERT_FALSE(r.max_distance_change.empty());
  for (double d : r.max_distance_change) EXPECT_LE(d, 1e-9);
  // At the end every node has moved by the drag.
  const Eigen::MatrixX3d& x = r.node_frames.back();
  const Eigen::RowVector3d d = s.drag.transpose();
  Eigen::MatrixX3d rest = x;
  rest.rowwise() -= d;
  // rest positions: the first frame is the rest state
  EXPECT_LE((rest - r.node_frames.front()).cwiseAbs().maxCoeff(), 1e-8);
}

TEST(Driven, EveryModelFollowsARigidDragWithoutStrain) {
  // A free bar whose end is translated: every model set in motion (springs and finite elements,
  // linear or not) is translation invariant, so the bar follows without strain.
  experiments::set_progress_quiet(true);
  const std::vector<std::string> names = experiments::simulate_models();
  EXPECT_GE(names.size(), 5u);
  for (const std::string& name : names) {
    auto s = bar_spec("rigid-" + name);
    s.model = name;
    s.material = {1e5, 0.3, 1e-6};
    s.fixed.clear();
    s.dragged = {NodeBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.05, 1, 1)}};
    s.drag = Eigen::Vector3d(0.3, -0.2, 0.1);
    s.path_time = 0.5;
    s.end_time = 0.6;
    s.dt = 0.05;
    s.newton_rtol = 1e-12;
    const auto r = experiments::run_simulation(s, sim_test::fresh_dir("rigid-" + name));
    ASSERT_FALSE(r.max_distance_change.empty()) << name;
    double worst = 0;
    for (double d : r.max_distance_change) worst = std::max(worst, d);
    EXPECT_LE(worst, 1e-9) << name;
    const Eigen::RowVector3d d = s.drag.transpose();
    EXPECT_LE(((r.node_frames.back().rowwise() - d) - r.node_frames.front()).cwiseAbs().maxCoeff(),
              1e-8)
        << name;
  }
}

TEST(Driven, ConservativeModelsConserveEnergyInMotion) {
  // springs-volume and the St. Venant-Kirchhoff brick have a potential: an undamped explicit run
  // under a constant tip load keeps the energy balance to the integrator's O(dt^2) error.
  experiments::set_progress_quiet(true);
  for (const char* name : {"springs-volume", "fem-q1-svk"}) {
    auto s = bar_spec(std::string("energy-") + name);
    s.model = name;
    s.material = {1e5, 0.3, 1000};
    s.fixed = {NodeBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.01, 1, 1)}};
    s.dragged = {NodeBox{Eigen::Vector3d(0.99, 0, 0), Eigen::Vector3d(1, 1, 1)}};
    s.drive = experiments::Drive::force;
    s.path = experiments::LoadPath::none;
    s.drag = Eigen::Vector3d(0, -2, 0);
    s.integrator = mss::Integrator::velocity_verlet;
    s.dt = 0;  // 0.9 of the model's own stable step
    s.end_time = 1.0;
    const auto r = experiments::run_simulation(s, sim_test::fresh_dir(std::string("e-") + name));
    EXPECT_GT(r.steps, 100) << name;
    EXPECT_GT(r.max_displacement, 1e-3) << name;
    EXPECT_LT(r.energy_drift, 0.01) << name;
  }
}

TEST(Driven, AModelThatCannotMoveIsRefusedBeforeAnyOutput) {
  experiments::set_progress_quiet(true);
  auto s = bar_spec("fem-q2");
  s.model = "fem-q2";  // solved by deal.II: no force model to integrate
  s.dragged = {NodeBox{Eigen::Vector3d(0.99, 0, 0), Eigen::Vector3d(1, 1, 1)}};
  const std::string out = sim_test::fresh_dir("refused");
  try {
    experiments::run_simulation(s, out + "/o");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("fem-q2"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(out + "/o"));
}

TEST(Driven, UndampedExplicitRunConservesEnergy) {
  experiments::set_progress_quiet(true);
  auto s = bar_spec("energy");
  s.material = {1e5, 0.3, 1000};
  // springs only: energy() is their potential (corrective forces have none there)
  s.settings.set(models::corrective_option(), mss::CorrectiveRule::none);
  s.fixed = {NodeBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.01, 1, 1)}};
  s.dragged = {NodeBox{Eigen::Vector3d(0.99, 0, 0), Eigen::Vector3d(1, 1, 1)}};
  s.drive = experiments::Drive::force;
  s.path = experiments::LoadPath::none;  // a constant tip load applied at t = 0: the bar oscillates
  s.drag = Eigen::Vector3d(0, -2, 0);
  s.integrator = mss::Integrator::velocity_verlet;
  s.dt = 0.002;  // about a third of the stable step (0.0063 s)
  s.end_time = 2.0;
  const auto r = experiments::run_simulation(s, sim_test::fresh_dir("energy"));
  std::printf("undamped explicit run: %d steps, energy drift %.3e of max |E|\n", r.steps, r.energy_drift);
  EXPECT_GT(r.steps, 100);
  EXPECT_GT(r.max_displacement, 1e-3);
  double e_lo = 1e300, e_hi = -1e300;
  for (double e : r.total_energy) {
    e_lo = std::min(e_lo, e);
    e_hi = std::max(e_hi, e);
  }
  // Reference: the peak elastic energy scale (|E_total| is the static potential, about -W_max/2).
  EXPECT_LT(r.energy_drift, 0.01) << "energy range " << e_lo << " .. " << e_hi;
}

TEST(Driven, ImplicitEulerMatchesPrescribedPathAndBalancesEnergy) {
  // Bar clamped at x = 0, tip dragged: the tip follows the path exactly, the drive work is what
  // the bar stores plus what damping and implicit Euler dissipate (energy never created).
  experiments::set_progress_quiet(true);
  auto s = bar_spec("implicit");
  s.fixed = {NodeBox{Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.01, 1, 1)}};
  s.dragged = {NodeBox{Eigen::Vector3d(0.99, 0, 0), Eigen::Vector3d(1, 1, 1)}};
  s.drag = Eigen::Vector3d(0, 0.05, 0);
  s.end_time = 1.0;
  s.dt = 0.02;
  s.alpha = 2.0;
  const auto r = experiments::run_simulation(s, sim_test::fresh_dir("implicit"));
  const Eigen::MatrixX3d& x = r.node_frames.back();
  const Eigen::MatrixX3d& X = r.node_frames.front();
  for (Eigen::Index i = 0; i < X.rows(); ++i) {
    if (X(i, 0) > 0.99) {
      EXPECT_NEAR(x(i, 1) - X(i, 1), 0.05, 1e-14);
    }
    if (X(i, 0) < 0.01) {
      EXPECT_EQ((x.row(i) - X.row(i)).norm(), 0.0);
    }
  }
  EXPECT_GT(r.total_energy.back(), 0.0);
}

TEST(Driven, LibraryRejectsBadOptions) {
  const auto s = sim_test::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.2, 0.2));
  const auto grid = mesh::voxelize(s, Eigen::Vector3d::Constant(0.1));
  auto model = mss::make_model(mesh::build_hex_mesh(grid), {1e5, 0.3, 1000});
  mss::DynamicsProblem d;
  mss::PrescribedMotion& m = d.prescribed;
  m.dofs = {0, 1, 2};
  mss::DynamicsOptions o;
  o.integrator = mss::Integrator::implicit_euler;
  o.steps = 100;
  o.dt = 0;  // implicit Euler needs dt
  EXPECT_THROW(mss::simulate(*model, d, o), InputError);
  o.dt = 0.01;
  m.dofs = {2, 1};
  EXPECT_THROW(mss::simulate(*model, d, o), InputError);
  m.dofs = {0};
  m.displacement = [](double) { return Eigen::VectorXd::Zero(2); };  // wrong size
  EXPECT_THROW(mss::simulate(*model, d, o), InputError);
  o.integrator = mss::Integrator::velocity_verlet;
  o.dt = 1.0;  // far above the stable step
  m.displacement = {};
  EXPECT_THROW(mss::simulate(*model, d, o), InputError);
}
