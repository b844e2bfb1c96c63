#pragma once
// Quasi-static equilibrium forces(x) + lambda f_ext = 0 by Newton-Raphson with load stepping and
// a backtracking line search on the residual norm; Dirichlet DOFs eliminated and ramped with the
// load. Sparse solves: CHOLMOD supernodal for a symmetric reduced tangent, UMFPACK otherwise
// (pattern analysed once, refactored per iteration), CG / BiCGSTAB, or GMRES preconditioned by
// a lattice multigrid V-cycle (multigrid.hpp) or the caller's solver for large meshes.
#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

enum class LinearSolver {
  /// CHOLMOD if the reduced tangent is symmetric (relative 1e-12), else UMFPACK; for
  /// unsymmetric tangents from StaticOptions::multigrid_min_dofs free DOFs on, `multigrid` on a
  /// brick lattice and `symmetrized` elsewhere.
  automatic,
  cholmod,    ///< Eigen::CholmodSupernodalLLT (falls back to UMFPACK if not positive definite)
  umfpack,    ///< Eigen::UmfPackLU
  iterative,  ///< CG + IncompleteCholesky (symmetric) or BiCGSTAB + IncompleteLUT
  /// Inexact Newton: GMRES on the exact tangent preconditioned by a CHOLMOD supernodal factor of
  /// its symmetric part (K + K^T)/2, the factor reused across iterations; the exact tangent
  /// (UMFPACK) if that fails (model.md section 4). `automatic` picks it for unsymmetric
  /// tangents with >= symmetrized_min_dofs free DOFs. `external`: quasi-Newton steps with the
  /// caller's solver on the symmetric part.
  symmetrized,
  external,  ///< StaticOptions::external (symmetrized, quasi-Newton like `symmetrized`)
  /// `external` with one lattice-multigrid V-cycle (StaticOptions::multigrid) of the tangent,
  /// rebuilt at every iteration (of its symmetric part without MultigridOptions::unsymmetric):
  /// brick meshes whose nodes lie on a rectilinear lattice (InputError otherwise).
  multigrid
};
inline constexpr Choice<LinearSolver> kLinearSolverChoices[] = {
    {LinearSolver::automatic, "automatic",
     "CHOLMOD (symmetric) or UMFPACK; large unsymmetric: multigrid or symmetrized"},
    {LinearSolver::automatic, "auto", "automatic"},
    {LinearSolver::cholmod, "cholmod", "CHOLMOD supernodal Cholesky"},
    {LinearSolver::umfpack, "umfpack", "UMFPACK LU"},
    {LinearSolver::iterative, "iterative", "CG or BiCGSTAB with incomplete factors"},
    {LinearSolver::symmetrized, "symmetrized",
     "GMRES preconditioned by a Cholesky factor of the symmetric part"},
    {LinearSolver::external, "external", "the caller's solver (StaticOptions::external)"},
    {LinearSolver::multigrid, "multigrid", "GMRES with a lattice-multigrid V-cycle"}};
/// The sparse solvers of the static and implicit dynamic Newton iterations.
inline constexpr Choices<LinearSolver> kLinearSolvers{"linear solver", kLinearSolverChoices};
class ExternalLinearSolver;

/// What to do with a singular reduced rest tangent (zero-energy modes, model.md section 5).
enum class SingularPolicy {
  minimum_norm,  ///< dense pseudo-inverse Newton steps if the load is orthogonal to the modes
  fail           ///< throw SolverError naming the mode count
};

/// The lattice multigrid V-cycle (multigrid.hpp). Defaults: on clamped brick blocks the
/// stationary iteration reduces the residual about 5x per cycle at every resolution tested
/// (tests/mss/test_multigrid.cpp).
struct MultigridOptions {
  int smoother_degree = 3;     ///< Chebyshev degree of each pre- and post-smoothing, >= 1
  double smoother_range = 15;  ///< lambda_max / lambda_min of the smoothed interval, > 1
  int eigen_iterations = 10;   ///< Lanczos steps for lambda_max of D^-1 A, >= 1
  /// A level is factored (the coarsest) when it has at most max(coarse_max_dofs,
  /// coarse_sqrt_factor sqrt(fine DOFs)) DOFs. A 3D lattice factor of n DOFs costs O(n^2), so
  /// the second term keeps it O(fine DOFs), as a V-cycle is, while the coarsest level, which
  /// solves the smooth fields the `deformation` rule's unsymmetric part acts on exactly, grows
  /// with the problem. Clamped cube, GMRES + V-cycles in all 4 Newton steps at 32^3 / 46^3 /
  /// 64^3 / 100^3 bricks: 34 / 32 / 40 / 82 with 2000 alone; with this rule 100^3 factors its
  /// 7,644-DOF level instead of a 1,029-DOF one and needs 60 (the others are unchanged).
  int coarse_max_dofs = 2000;     ///< >= 1
  double coarse_sqrt_factor = 5;  ///< >= 0
  bool hourglass_branch = true;   ///< the finest level's second (hourglass envelope) space
  /// An unsymmetric tangent's V-cycle is built from the tangent itself (Galerkin levels of the
  /// unsymmetric matrix, UMFPACK at the coarsest), not from its symmetric part. The
  /// `deformation` rule's unsymmetric part acts on smooth fields, which only the coarse levels
  /// see: with the symmetric part's V-cycle, GMRES on a clamped cube's third Newton step needed
  /// 10 / 14 / 26 iterations at 32^3 / 46^3 / 64^3 bricks, with this one 6 / 6 / 7.
  bool unsymmetric = true;
};

struct StaticOptions {
  int load_steps = 1;
  int max_iterations = 50;  ///< per load step
  double rtol = 1e-10;      ///< converged when |r| <= rtol |load| (+ atol)
  double atol = 0;          ///< absolute floor, N
  LinearSolver linear = LinearSolver::automatic;
  double iterative_tol = 1e-12;
  int iterative_max_iterations = 20000;
  SingularPolicy singular = SingularPolicy::minimum_norm;
  /// Zero-mode detection (dense SVD of the reduced rest tangent, ~1 s at 1500 DOFs) and the
  /// pseudo-inverse run up to this many free DOFs; above it a singular tangent is only caught by
  /// the factorization (exact zero pivot) or by the linear-residual check of each solve.
  int max_dense_dofs = 1200;
  int line_search_max = 12;  ///< halvings
  /// Watchdog: the first full Newton step of a load step is taken without the decrease test if
  /// it raises |r| at most this factor; the next full step must pass the test against the point
  /// before it (else the iteration goes back there and backtracks). <= 1: plain backtracking.
  double watchdog_growth = 10;
  double divergence_factor = 1e6;  ///< |r| above this times the step's reference: diverged
  int max_stagnant = 4;            ///< consecutive line-search failures: stagnation
  /// `automatic` uses the symmetrized quasi-Newton iteration for unsymmetric tangents from this
  /// many free DOFs on (UMFPACK below).
  int symmetrized_min_dofs = 3000;
  /// `automatic` uses `multigrid` instead of `symmetrized` from this many free DOFs on when the
  /// nodes are on a brick lattice (3D models; 0: never). Measured on clamped cantilevers, both
  /// with the default GMRES tolerance: 3,675 DOFs 0.080 s against 0.24 s, 8,019 DOFs 0.38 s
  /// against 1.13 s, the same Newton iterations.
  int multigrid_min_dofs = 3000;
  /// `symmetrized`: GMRES (relative 1e-8) on the exact tangent, preconditioned by the
  /// symmetric-part factor; refactored after a solve needing more than gmres_refactor_iterations.
  /// The lattice multigrid of an unsymmetric tangent (MultigridOptions::unsymmetric) is rebuilt
  /// after every solve instead: its levels keep their pattern, so a rebuild costs about 2 s at
  /// 64^3 bricks, and the clamped cube there needs 18 GMRES iterations in its 4 Newton steps
  /// instead of 58 with the first iterate's hierarchy (44 s against 77 s in all).
  int gmres_max_iterations = 300;
  /// Krylov vectors kept: restart + 1 vectors of the free DOFs, twice that with an inner
  /// iterative external solver (flexible GMRES).
  int gmres_restart = 50;
  int gmres_refactor_iterations = 20;
  /// GMRES relative tolerance of each inexact Newton step. 0 (default): 1e-8. > 0: the
  /// Eisenstat-Walker forcing term (choice 2, gamma 0.9, alpha 2, SIAM J. Sci. Comput. 17, 1996)
  /// started at this value, safeguarded, at most 0.1 and never tighter than needed to reach
  /// rtol: fewer Krylov iterations far from the solution, more Newton iterations.
  double gmres_forcing_start = 0;
  MultigridOptions multigrid;  ///< LinearSolver::multigrid
  /// Used by LinearSolver::external (symmetric quasi-Newton matrix passed to factor()).
  std::shared_ptr<ExternalLinearSolver> external;
};

struct StaticResult {
  Eigen::VectorXd x;                           ///< final positions, flat 3N
  Eigen::MatrixX3d displacements;              ///< #N by 3, metres
  Eigen::VectorXd reactions;                   ///< forces(x) + f_ext at every DOF (0 at free DOFs)
  std::vector<int> iterations;                 ///< Newton iterations per load step
  std::vector<std::vector<double>> residuals;  ///< |r| history per load step (before each step)
  int zero_energy_modes = 0;                   ///< counted when the reduced system is small enough
  bool singular = false;                       ///< solved by minimum-norm steps
  bool converged_at_roundoff = false;          ///< stopped at the round-off floor above rtol
  std::string linear_solver;  ///< "cholmod" | "umfpack" | "cg" | "bicgstab" | "pinv" |
                              ///< "cholmod-symmetrized" | "<external>-symmetrized" |
                              ///< "lattice-mg-gmres" (the unsymmetric tangent's V-cycle)
  int factorizations = 0;     ///< numeric factorizations (or external factor() calls)
  int linear_iterations = 0;  ///< external iterative solver: inner iterations summed
};

/// Equilibrium of `model` under f_ext (flat 3N, N) and prescribed displacements (dof -> metres).
/// Planar models add their z DOFs as fixed. Throws SolverError naming the load step and the cause
/// (NaN/Inf, divergence, stagnation, no convergence, singular tangent).
StaticResult solve_static(ForceModel& model, const Eigen::VectorXd& f_ext,
                          const std::map<int, double>& dirichlet, const StaticOptions& opt = {});

/// The linear (infinitesimal) response about the rest configuration: K u = f_ext with K the
/// rest tangent, u prescribed on the Dirichlet DOFs; one factorization (CHOLMOD for a symmetric
/// tangent, UMFPACK otherwise), no Newton iteration, so no cancellation in x - X either.
/// Throws SolverError if the reduced tangent is singular (zero-energy modes, model.md section 5:
/// a relative residual above 1e-8 or a non-finite solution).
StaticResult solve_linear_response(const ForceModel& model, const Eigen::VectorXd& f_ext,
                                   const std::map<int, double>& dirichlet);

/// Builds the model of the problem (make_model(problem, model): the Baudet rule `applied` carries
/// the problem's F_i) and solves it under its consistent nodal loads and Dirichlet sets. Throws
/// InputError for invalid input (before any solve).
StaticResult solve_static(const mesh::Problem& problem, const ModelOptions& model = {},
                          const StaticOptions& opt = {});

}  // namespace mssfem::mss
