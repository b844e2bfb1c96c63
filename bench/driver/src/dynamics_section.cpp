// `mssfem bench`, section "dynamics": implicit Euler at 100x the stable step against the
// explicit step `simulate` takes, on the gravity-loaded cantilever, for equal simulated time;
// and the kernels an implicit step is made of. Timings only here, never in tests.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/lattice/explicit_stepper.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/lattice/multigrid.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "sections.hpp"

namespace mssfem::bench {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Mean seconds of `reps` calls of f after one warm-up call.
template <class F>
double mean_seconds(int reps, F&& f) {
  f();
  const auto t0 = Clock::now();
  for (int i = 0; i < reps; ++i) f();
  return since(t0) / reps;
}

/// The parts of one implicit Euler Newton update at the explicit run's final state x, with the
/// solver `automatic` takes on this lattice: the Jacobian K(x) + M / dt^2 on the free DOFs, its
/// V-cycle (the lattice multigrid built from it), one Jacobian product, one residual (the
/// model's forces, as the Newton loop evaluates them).
struct UpdateParts {
  double forces = 0, product = 0, vcycle = 0, hierarchy = 0;
};

UpdateParts update_parts(const mesh::Problem& p, mss::MassSpringModel& model,
                         const std::vector<int>& fixed, const Eigen::VectorXd& x, double dt) {
  UpdateParts u;
  u.forces = mean_seconds(50, [&] { (void)model.forces(x); });
  const mss::ReducedSystem rs(model.num_dofs(), fixed);
  auto J = std::make_shared<mss::RowMajorMatrix>();
  rs.extract_ff_rows_into(model.tangent(x), *J);
  for (int i = 0; i < rs.num_free(); ++i) {
    const int dof = rs.free_dofs()[static_cast<size_t>(i)];
    J->coeffRef(i, i) += model.masses()(dof / 3) / (dt * dt);
  }
  auto mg = mss::make_lattice_multigrid(p.mesh.nodes, fixed);
  u.hierarchy = mean_seconds(2, [&] { mg->factor_unsymmetric(J); });
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(rs.num_free(), -1.0, 1.0);
  Eigen::VectorXd z;
  u.vcycle = mean_seconds(50, [&] { z = mg->solve(b); });
  u.product = mean_seconds(50, [&] { z.noalias() = *J * b; });
  return u;
}

/// Implicit Euler (`automatic`: the lattice multigrid from 3000 free DOFs) and, for comparison,
/// UMFPACK with the same factor reuse, over `implicit_steps` steps of 100x the explicit step;
/// the explicit run (ExplicitStepper, one fused pass per step on this lattice) over the same
/// simulated time.
void dynamics_at(const std::string& res, int implicit_steps, bool main_rows,
                 std::vector<Figure>& out) {
  const std::string b = "dynamics_cantilever_" + res;
  const auto add = [&](const std::string& m, double v, const std::string& unit) {
    out.push_back({b, m, v, unit});
  };
  const mesh::Problem p = experiments::cantilever_spec(experiments::CommonOptions{}).build(res);
  auto model = mss::make_model(p.mesh, p.material);
  const Eigen::VectorXd fext = mss::flatten(mesh::consistent_nodal_loads(p));
  const std::map<int, double> dir = mesh::dirichlet_dofs(p);
  std::vector<int> fixed;
  for (const auto& kv : dir) fixed.push_back(kv.first);
  const double dt_e = 0.9 * mss::stable_time_step(*model, fixed), dt_i = 100 * dt_e;
  const int explicit_steps = 100 * implicit_steps;
  Eigen::VectorXd minv(fext.size());
  for (Eigen::Index d = 0; d < minv.size(); ++d)
    minv(d) = dir.count(static_cast<int>(d)) ? 0.0 : 1.0 / model->masses()(d / 3);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(fext.size());
  {
    mss::ExplicitStepper warm(*model, model->rest_positions(), zero, minv, fext);
    warm.step(dt_e);
  }
  auto t0 = Clock::now();
  mss::ExplicitStepper stepper(*model, model->rest_positions(), zero, minv, fext);
  stepper.step(dt_e, explicit_steps);
  const double t_exp = since(t0);
  const Eigen::VectorXd x = stepper.positions();
  const mss::DynamicsProblem held = mss::DynamicsProblem::held(dir, fext);
  mss::DynamicsOptions dop;
  dop.integrator = mss::Integrator::implicit_euler;
  dop.dt = dt_i;
  dop.steps = implicit_steps;
  // The round-off floor of the spring forces (k (l - L0) at |x| ~ 0.4 m) is ~4e-9 of the
  // gravity load per node here: the default 1e-10 is out of reach.
  dop.newton_rtol = 1e-7;
  t0 = Clock::now();
  const mss::DynamicsResult ir = mss::simulate(*model, held, dop);
  const double t_imp = since(t0);
  dop.linear = mss::LinearSolver::umfpack;
  t0 = Clock::now();
  const mss::DynamicsResult dr = mss::simulate(*model, held, dop);
  const double t_dir = since(t0);
  std::printf("  %s: implicit %s %.2f s, umfpack %.2f s, explicit %.3f s\n", b.c_str(),
              ir.linear_solver.c_str(), t_imp, t_dir, t_exp);
  const double step_e = t_exp / explicit_steps, step_i = t_imp / implicit_steps;
  add("free_dofs", static_cast<double>(fext.size()) - static_cast<double>(dir.size()), "");
  if (main_rows) {
    add("explicit_dt", dt_e, "s");
    add("implicit_dt", dt_i, "s");
    add("simulated_time", implicit_steps * dt_i, "s");
  }
  add("explicit_seconds_per_step", step_e, "s");
  add("implicit_seconds_per_step", step_i, "s");
  add("implicit_newton_iterations", ir.newton_iterations, "");
  add("implicit_factorizations", ir.factorizations, "");
  add("implicit_gmres_iterations", static_cast<double>(ir.linear_iterations), "");
  add("implicit_umfpack_seconds_per_step", t_dir / implicit_steps, "s");
  add("implicit_umfpack_over_default", t_dir / t_imp, "");
  add("implicit_over_explicit_step_cost", step_i / step_e, "");
  add("implicit_over_explicit_equal_time", t_imp / t_exp, "");
  add("implicit_umfpack_vs_default_max_difference_over_max_u",
      (ir.x - dr.x).cwiseAbs().maxCoeff() /
          std::max(1e-300, (dr.x - model->rest_positions()).cwiseAbs().maxCoeff()),
      "");
  if (!main_rows) return;
  add("tip_displacement_difference_over_max",
      (ir.x - x).cwiseAbs().maxCoeff() /
          std::max(1e-300, (x - model->rest_positions()).cwiseAbs().maxCoeff()),
      "");
  // What one Newton update costs, in explicit steps. The cheapest implicit step converges
  // after one update with one GMRES iteration: two residuals, one product, one V-cycle.
  const UpdateParts u = update_parts(p, *model, fixed, x, dt_i);
  add("newton_residual_seconds", u.forces, "s");
  add("jacobian_product_seconds", u.product, "s");
  add("vcycle_seconds", u.vcycle, "s");
  add("hierarchy_rebuild_seconds", u.hierarchy, "s");
  add("gmres_iteration_over_explicit_step", (u.product + u.vcycle) / step_e, "");
  add("one_update_step_over_explicit_equal_time",
      (2 * u.forces + u.product + u.vcycle) / (100 * step_e), "");
}

}  // namespace

std::vector<Figure> bench_dynamics(bool quick) {
  std::printf(
      "\n[4] dynamics: cantilever, implicit Euler (100x dt) vs symplectic Euler (stable dt)\n");
  std::vector<Figure> out;
  if (quick) {
    dynamics_at("16x4x4", 3, true, out);
    return out;
  }
  dynamics_at("32x8x8", 50, true, out);
  dynamics_at("64x16x16", 10, false, out);
  return out;
}

}  // namespace mssfem::bench
