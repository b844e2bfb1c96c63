#pragma once
// Internal to mss: the time-stepping loop shared by simulate (dynamics.cpp, paper section 5.2)
// and simulate_driven (driven_dynamics.cpp). Both integrate
//   M a = f(x) + f_ext(t) - C v,   C = alpha M + beta K0 (Rayleigh, K0 the rest tangent),
// with the fixed DOFs of a ReducedSystem held or moved by the caller. The caller supplies what
// differs: the fixed-DOF values of each step, the load, the explicit schemes' kinematics, the
// energy bookkeeping and the per-step report. Defined in dynamics.cpp.
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss::detail {

/// Lumped mass matrix on the flat 3N DOFs: M (node mass on each of its 3 DOFs) and M^-1 on the
/// free DOFs (0 on the fixed ones).
struct DofMasses {
  Eigen::VectorXd M, Minv;
};
/// Throws InputError "<caller>: node i has zero mass ..." if a free DOF has no mass.
DofMasses dof_masses(const ForceModel& model, const ReducedSystem& rs, const std::string& caller);

/// Newton on the implicit Euler residual, and the wording of its errors.
struct ImplicitEulerOptions {
  LinearSolver linear = LinearSolver::automatic;
  int max_iterations = 25;
  double rtol = 1e-10;  ///< |r_free| <= rtol (|inertia| + |f_int| + |f_ext|), free parts
  /// Modified Newton: keep the factor (across iterations and steps) while each iteration cuts
  /// the residual by at least this factor; 0: full Newton.
  double reuse_factor_rate = 0.2;
  /// Round-off floor: |r_free| at or below it counts as converged whatever rtol (-inf: none).
  double r_floor = -std::numeric_limits<double>::infinity();
  /// The convergence test also follows the last of the max_iterations updates (max_iterations
  /// + 1 tests); otherwise each of the max_iterations tests is followed by an update.
  bool test_after_last_update = false;
  /// `automatic` with an unsymmetric tangent from this many free DOFs of a 3D lattice mesh (0:
  /// never), or `multigrid`: the Jacobian is solved by GMRES preconditioned by one V-cycle of
  /// the lattice multigrid built from the Jacobian itself (factor_unsymmetric), and modified
  /// Newton keeps the Jacobian and its V-cycle instead of a factor. (Measured with the default
  /// model, implicit Euler at 100x the stable step: 1.7x faster than UMFPACK at 7,776 free DOFs,
  /// 6.4x at 55,488.)
  int multigrid_min_dofs = 3000;
  MultigridOptions multigrid;
  /// Relative GMRES tolerance of each multigrid Newton update (inexact Newton), loosened to
  /// half of what the Newton tolerance needs when that is looser. Modified Newton's stale
  /// Jacobian already limits each update's contraction: implicit Euler at 100x the stable
  /// step, cantilever 32x8x8, 50 steps, 1e-6 / 1e-4 / 1e-3 / 1e-2 / 1e-1: 142 / 145 / 151 /
  /// 162 / 193 Newton updates, 795 / 628 / 534 / 374 / 334 GMRES iterations, 36 / 30 / 28 /
  /// 24 / 23 ms per step.
  double gmres_tol = 1e-2;
  int gmres_max_iterations = 300;
  int gmres_restart = 50;
  std::string caller;       ///< error message prefix: "simulate", "simulate_driven"
  std::string nan_hint;     ///< appended to the NaN/Inf residual error
  std::string newton_hint;  ///< appended to the no-convergence error
};

/// What the time loop calls; advance and report are required, start is optional.
struct StepHooks {
  /// After each step (step >= 1, t = step dt) and once at step 0 (t = 0); false stops.
  std::function<bool(int step, double t)> report;
  /// Once, after the step-0 report (e.g. the initial acceleration of velocity Verlet).
  std::function<void()> start;
  /// From t1 - dt to t1 = step dt.
  std::function<void(int step, double t1)> advance;
};

class TimeLoop {
 public:
  /// Assembles K0 = tangent(X). model, rs must outlive the loop.
  TimeLoop(ForceModel& model, const ReducedSystem& rs, DofMasses masses, double dt, double alpha,
           double beta);
  ~TimeLoop();
  TimeLoop(const TimeLoop&) = delete;
  TimeLoop& operator=(const TimeLoop&) = delete;

  /// Enables implicit_euler (creates its linear solver).
  void use_implicit_euler(ImplicitEulerOptions opt);

  const Eigen::VectorXd& M() const { return masses_.M; }
  const SparseMatrix& rest_tangent() const { return K0_; }
  bool damped() const { return alpha_ > 0 || beta_ > 0; }
  /// Rayleigh damping force C v = alpha M v + beta K0 v.
  Eigen::VectorXd damping(const Eigen::VectorXd& v) const;
  /// a = M^-1 (f(x) + f_ext - C v) on the free DOFs, 0 on the fixed ones; *F (if given) gets
  /// the total force f(x) + f_ext - C v.
  Eigen::VectorXd accel(const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                        const Eigen::VectorXd& f_ext, Eigen::VectorXd* F = nullptr) const;

  /// Implicit Euler from (xo, vo) over dt: Newton on the free DOFs of
  ///   R(x1) = M (x1 - xo - dt vo) / dt^2 - f(x1) - f1 + C (x1 - xo) / dt = 0,
  /// the Jacobian K(x1) + beta K0 / dt + M (1 / dt^2 + alpha / dt), from the predictor
  /// xo + dt vo whose fixed DOFs `constrain` sets (they stay there). Returns R at x1: on the
  /// fixed DOFs the reactions. `where` names the step in errors ("step 3", "step 3 (t = ...)").
  /// With a0 (the acceleration at xo): Newmark average acceleration instead,
  ///   R(x1) = M (4 (x1 - xo - dt vo) / dt^2 - a0) - f(x1) - f1 + C (2 (x1 - xo) / dt - vo),
  /// Jacobian K(x1) + 2 beta K0 / dt + M (4 / dt^2 + 2 alpha / dt), predictor + dt^2 a0 / 4.
  /// Throws SolverError on a NaN/Inf residual or no convergence.
  Eigen::VectorXd implicit_euler(Eigen::VectorXd& x, const Eigen::VectorXd& xo,
                                 const Eigen::VectorXd& vo, const Eigen::VectorXd& f1,
                                 const std::function<void(Eigen::VectorXd&)>& constrain,
                                 const std::string& where, const Eigen::VectorXd* a0 = nullptr);
  /// Newton updates of the last implicit_euler step and of all steps; numeric factorizations
  /// (multigrid: hierarchies built); GMRES iterations (multigrid).
  int step_iterations() const { return step_iterations_; }
  long long newton_iterations() const { return newton_iterations_; }
  long long factorizations() const { return factorizations_; }
  long long linear_iterations() const { return linear_iterations_; }
  std::string linear_solver() const;  ///< the solver's name, "explicit" without implicit Euler

  /// report(0, 0), start(), then advance(step, step dt) and report(step, step dt) for step = 1
  /// .. steps while report returns true. Returns the number of steps taken.
  int run(int steps, const StepHooks& hooks) const;

 private:
  ForceModel& model_;
  const ReducedSystem& rs_;
  DofMasses masses_;
  Eigen::VectorXd Mfree_;
  double dt_, alpha_, beta_;
  SparseMatrix K0_;
  ImplicitEulerOptions implicit_;
  std::unique_ptr<LinearSolve> lin_;
  std::shared_ptr<ExternalLinearSolver> mg_;  // the lattice multigrid (null: lin_)
  std::shared_ptr<RowMajorMatrix> J_;         // the Jacobian of mg_'s hierarchy, free DOFs
  bool have_factor_ = false;                  // kept across steps (modified Newton)
  int step_iterations_ = 0;
  long long newton_iterations_ = 0, factorizations_ = 0, linear_iterations_ = 0;
};

}  // namespace mssfem::mss::detail
