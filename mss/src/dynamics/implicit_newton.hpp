#pragma once
// Internal to mss: Newton on the equations of one implicit step (implicit_euler.cpp,
// newmark.cpp), modified Newton with factor reuse, the factor from CHOLMOD or UMFPACK, or the
// Jacobian's lattice multigrid V-cycle preconditioning GMRES with inexact updates.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <string>

#include "dynamics/moving_body.hpp"
#include "dynamics/time_integrator.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss::detail {

struct NewtonOptions {
  LinearSolver linear = LinearSolver::automatic;
  int max_iterations = 30;
  double rtol = 1e-10;  ///< |r_free| <= rtol (|inertia| + |f_int| + |f_ext|), free parts
  /// Modified Newton: keep the factor (across iterations and steps) while each iteration cuts
  /// the residual by at least this factor; 0: full Newton.
  double reuse_factor_rate = 0.2;
  /// Round-off floor: |r_free| at or below it counts as converged whatever rtol (-inf: none).
  double r_floor = -std::numeric_limits<double>::infinity();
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
  std::string newton_hint;  ///< appended to the no-convergence error
};
/// The Newton options of DynamicsOptions (the round-off floor of the body if asked for).
NewtonOptions newton_options(const MovingBody& body, const DynamicsOptions& opt);

class ImplicitNewton {
 public:
  /// Picks the linear solver (InputError for `multigrid` off a lattice). body must outlive it.
  ImplicitNewton(const MovingBody& body, NewtonOptions opt);
  ~ImplicitNewton();
  ImplicitNewton(const ImplicitNewton&) = delete;
  ImplicitNewton& operator=(const ImplicitNewton&) = delete;

  /// Implicit Euler from (xo, vo) over dt to t1: Newton on the free DOFs of
  ///   R(x1) = M (x1 - xo - dt vo) / dt^2 - f(x1) - f1 + C (x1 - xo) / dt = 0,
  /// the Jacobian K(x1) + beta K0 / dt + M (1 / dt^2 + alpha / dt), from the predictor
  /// xo + dt vo with the fixed DOFs imposed at t1 (they stay there). Returns R at x1: on the
  /// fixed DOFs the reactions. `where` names the step in errors.
  /// With a0 (the acceleration at xo): Newmark average acceleration instead,
  ///   R(x1) = M (4 (x1 - xo - dt vo) / dt^2 - a0) - f(x1) - f1 + C (2 (x1 - xo) / dt - vo),
  /// Jacobian K(x1) + 2 beta K0 / dt + M (4 / dt^2 + 2 alpha / dt), predictor + dt^2 a0 / 4.
  /// Throws SolverError on a NaN/Inf residual or no convergence.
  Eigen::VectorXd solve(Eigen::VectorXd& x, const Eigen::VectorXd& xo, const Eigen::VectorXd& vo,
                        const Eigen::VectorXd& f1, double t1, const std::string& where,
                        const Eigen::VectorXd* a0 = nullptr);
  /// Newton updates of the last step and of all steps; numeric factorizations (multigrid:
  /// hierarchies built); GMRES iterations (multigrid); the solver's name.
  int step_iterations() const { return step_iterations_; }
  long long newton_iterations() const { return newton_iterations_; }
  long long factorizations() const { return factorizations_; }
  long long linear_iterations() const { return linear_iterations_; }
  std::string linear_solver() const;
  /// The four counts above as an integrator's report.
  IntegratorReport report() const {
    IntegratorReport r;
    r.newton_iterations = newton_iterations_;
    r.factorizations = factorizations_;
    r.linear_iterations = linear_iterations_;
    r.linear_solver = linear_solver();
    return r;
  }

 private:
  /// J = K(x) + beta dvdx K0 + M (c / dt^2 + alpha dvdx) on the free DOFs, factored (or its
  /// multigrid hierarchy built).
  void refactor(const Eigen::VectorXd& x, double c, double dvdx, const std::string& what);
  /// x -= J^-1 r (scattered to the free DOFs); rn = |r|, scale as in the convergence test.
  void update(Eigen::VectorXd& x, const Eigen::VectorXd& r, double rn, double scale,
              const std::string& what);

  const MovingBody& body_;
  NewtonOptions opt_;
  std::unique_ptr<LinearSolve> lin_;
  std::shared_ptr<ExternalLinearSolver> mg_;  // the lattice multigrid (null: lin_)
  std::shared_ptr<RowMajorMatrix> J_;         // the Jacobian of mg_'s hierarchy, free DOFs
  bool have_factor_ = false;                  // kept across steps (modified Newton)
  int step_iterations_ = 0;
  long long newton_iterations_ = 0, factorizations_ = 0, linear_iterations_ = 0;
};

}  // namespace mssfem::mss::detail
