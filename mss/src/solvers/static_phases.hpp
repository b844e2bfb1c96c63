#pragma once
// The phases of mss::solve_static and the state they share, laid out like deal.II's step-8
// tutorial (setup_system, assemble_system, solve, output_results). static_solver.cpp: the
// reduced system (free DOFs, Dirichlet ramp), the zero-mode check (model.md section 5), the
// load steps with their Newton iterations and the result. static_phases.cpp: the linear solve
// of one iteration (direct, symmetrized GMRES, external; model.md section 4) and its
// globalisation (watchdog line search, round-off floor, stagnation).
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss::static_phases {

/// The eliminated DOFs of one solve (setup_system).
struct Constraints {
  std::vector<int> fixed;  ///< Dirichlet DOFs and a planar model's z DOFs, ascending
  Eigen::VectorXd uD;      ///< their prescribed displacements at load factor 1 (fixed order), m
};

/// What one static solve carries from phase to phase.
struct StaticSolve {
  StaticSolve(ForceModel& model, const Eigen::VectorXd& f_ext, const StaticOptions& opt,
              Constraints constraints);

  ForceModel& model;
  const Eigen::VectorXd& f_ext;  ///< external load at load factor 1, flat 3N, N
  const StaticOptions& opt;
  const std::vector<int> fixed;  ///< Constraints::fixed
  const Eigen::VectorXd uD;      ///< Constraints::uD, m
  const ReducedSystem rs;        ///< free/fixed maps of `fixed`
  Eigen::VectorXd x;             ///< current positions, flat 3N, m (rest positions at the start)
  StaticResult res;              ///< counters, flags and histories, filled as the solve runs

  // Linear solvers (setup_linear_solvers) and what they keep between iterations.
  std::unique_ptr<LinearSolve> lin;  ///< exact reduced tangent, or its pseudo-inverse if singular
  std::unique_ptr<LinearSolve> sym;  ///< symmetric part (quasi-Newton); null if never used
  /// Quasi-Newton steps (LinearSolver::symmetrized / external); cleared for the rest of the
  /// solve once GMRES or its preconditioner fails or its step gives no descent.
  bool quasi_newton = false;
  bool sym_factored = false;    ///< the symmetric part has been factored (sym or opt.external)
  bool refactor_due = false;    ///< the last GMRES solve took > gmres_refactor_iterations
  bool exact_factored = false;  ///< the exact tangent has been factored (lin)
  /// Reduced tangent rows of the quasi-Newton iterations, overwritten in place (fixed pattern);
  /// opt.external may read their symmetric part through this pointer instead of a copy. At most
  /// two matrices of the free DOFs coexist besides the preconditioner: at 1e6 bricks each is 3 GB.
  std::shared_ptr<RowMajorMatrix> rows;
  bool external_reads_rows = false;  ///< opt.external was factored from `rows` (shared)
  /// Full tangent of the quasi-Newton iterations, refilled in place by tangent_into (one
  /// allocation); freed after each extraction above kKeptTangentNonzeros (1e6 bricks: 3 GB).
  SparseMatrix tangent_buffer;
  double kmax = 0;  ///< largest |K_ij| of the last assembled tangent, N/m (round-off floor)
};

/// The point a non-monotone first step left (the watchdog of the line search).
struct Watch {
  Eigen::VectorXd x, dx;  ///< positions and the full Newton step taken from them, m
  double rn, rt;          ///< |r| at x and at x + dx, N
};

/// The Newton iteration of one load step.
struct LoadStep {
  int s = 0;                   ///< 1-based index of the load step
  int steps = 0;               ///< StaticOptions::load_steps
  double lambda = 0;           ///< load factor s / steps of the loads and prescribed displacements
  Eigen::VectorXd f;           ///< lambda f_ext, flat 3N, N
  std::vector<double> hist;    ///< |r| at the free DOFs before each iteration, N
  int it = 0;                  ///< iterations done (the prescribed-displacement predictor is one)
  int stagnant = 0;            ///< consecutive iterations whose line search found no decrease
  double r_first = -1;         ///< max(|r|, reference) at the first residual, N; -1 before it
  double eta = 0;              ///< Eisenstat-Walker forcing term of the last GMRES solve
  std::optional<Watch> watch;  ///< set while a non-monotone first step is on probation
  int newton_steps = 0;        ///< line searches done (the watchdog applies to the first only)
};

/// The residual of the current iterate.
struct Residual {
  Eigen::VectorXd r;  ///< forces(x) + f at the free DOFs, N
  double rn = 0;      ///< |r|, N
  double ref = 0;     ///< |f| + |forces(x) + f at the fixed DOFs|, N: the scale of rtol
};

/// What the globalisation of one Newton step did.
enum class Globalised {
  stepped,   ///< x moved along the (watched, backtracked or best) step
  retry,     ///< the quasi-Newton step gave no descent: x kept, exact tangent from now on
  roundoff,  ///< no decrease at the round-off floor: converged (StaticResult flag set)
};

/// "load step s/steps, iteration it": the context of SolverError messages.
std::string where(const LoadStep& ls);

/// Predictor of a load step with prescribed-displacement increment dD (fixed order, m):
/// K_ff dx_f = r_f - K_fD dD, then x_D += dD. Counts as one iteration.
void predictor(StaticSolve& st, LoadStep& ls, const Eigen::VectorXd& dD);

/// The Newton step of one iteration (full 3N, 0 at the fixed DOFs), m: inexact quasi-Newton
/// while st.quasi_newton holds, else the exact tangent. Throws SolverError if it is not finite.
Eigen::VectorXd newton_step(StaticSolve& st, LoadStep& ls, const Residual& rr);

/// Backtracking line search on |r| with a watchdog along dx from st.x, |r| = rn there; moves
/// st.x unless it returns retry or roundoff. May replace dx (the watched step). Throws
/// SolverError when every trial fails or after max_stagnant failed searches.
Globalised line_search(StaticSolve& st, LoadStep& ls, double rn, Eigen::VectorXd& dx);

}  // namespace mssfem::mss::static_phases
