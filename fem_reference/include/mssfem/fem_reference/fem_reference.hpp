#pragma once
// Small-strain isotropic linear elasticity with deal.II on the SAME brick mesh, boundary sets and
// loads as the mass-spring model (mssfem::mesh::Problem): the ground truth every MSS error is
// measured against. This header deliberately includes no deal.II header (pimpl / Eigen types), so
// code that includes it stays cheap to compile.
//
// Serial and distributed runs share one code path: a parallel::distributed::Triangulation (p4est)
// on MPI_COMM_SELF (serial) or MPI_COMM_WORLD (FemOptions::distributed). MPI is initialised on
// first use if the caller has not done so (tests); programs run under mpirun should create an
// MpiSession at the top of main().
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::fem_reference {

/// A vector field of the rest position (metres in, metres / N per m^3 out).
using VectorField = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

struct FemOptions {
  enum class Solver {
    Auto,    ///< Direct when the DOF count is <= direct_max_dofs, AmgCg otherwise
    Direct,  ///< SparseDirectUMFPACK on one rank, Amesos KLU when distributed
    AmgCg    ///< CG + Trilinos ML AMG with the six rigid-body modes as near-null space
  };
  int degree = 1;       ///< FE_Q degree p in {1, 2, 3}
  int refinements = 0;  ///< global refinements r of the brick mesh (each brick -> 8^r cells)
  Solver solver = Solver::Auto;
  long long direct_max_dofs = 5000;  ///< Auto switches to AmgCg above this (UMFPACK: 4 s at 8k Q2)
  double cg_rtol = 1e-10;            ///< CG stops at |r| <= cg_rtol |b|
  int max_iterations = 1000;         ///< CG iteration limit; exceeding it is a SolverError
  bool distributed = false;  ///< true: partition over MPI_COMM_WORLD (collective on all ranks)
  bool verbose = false;      ///< progress on stderr (rank 0)

  // Hooks for verification (patch test, manufactured solutions); empty by default.
  VectorField vertex_transform;  ///< applied to every vertex after refinement (distorted meshes)
  VectorField extra_body_force;  ///< N/m^3, added to rho g
  VectorField exact_solution;    ///< when set, FemSolution::l2_error is computed
};

struct FemSolution {
  Eigen::MatrixX3d u_at_points;  ///< displacement at each sample point, metres (on every rank)
  double max_abs_u = 0;          ///< max_n |u_at_points.row(n)|
  long long dofs = 0;
  long long cells = 0;
  int degree = 1;
  int refinements = 0;
  int mpi_ranks = 1;
  std::string solver;            ///< "direct-umfpack", "direct-amesos-klu" or "amg-cg"
  int iterations = 0;            ///< CG iterations (0 for direct)
  double relative_residual = 0;  ///< |A u - b| / |b| after the solve
  double setup_s = 0, assemble_s = 0, solve_s = 0, evaluate_s = 0, output_s = 0, total_s = 0;
  double l2_error = -1;  ///< ||u_h - u_exact||_L2 when FemOptions::exact_solution is set
};

/// Solves the problem; evaluates u at sample_points (#P x 3 rest positions inside the mesh,
/// tolerance ~1e-6 of a cell) and writes displacement, stress (sigma_xx..sigma_xy) and von Mises
/// to a .vtu when vtu_path is not empty. Throws InputError for bad problems (unknown or empty
/// sets, no Dirichlet condition, a face in two used sets, sample points outside the mesh, bad
/// options) and SolverError when the solver fails (CG not converged within max_iterations,
/// singular matrix, non-finite result). Collective over MPI_COMM_WORLD when options.distributed.
FemSolution solve_fem(const mesh::Problem& problem, const FemOptions& options,
                      const Eigen::MatrixX3d& sample_points, const std::string& vtu_path = "");

/// One refinement step of a converged reference, (degree, refinements).
struct RefinementStep {
  int degree = 2;
  int refinements = 0;
};

struct ConvergenceRow {
  int degree = 0;
  int refinements = 0;
  long long dofs = 0;
  double change = -1;  ///< relative change vs the previous row (-1 for the first)
  double max_abs_u = 0;
  int iterations = 0;  ///< of the linear solver (0: direct), summed over Newton's steps
  int newton_iterations = 0;  ///< finite strain: over all load increments
  bool nested = false;        ///< finite strain: converged from the previous row's solution
  double seconds = 0;  ///< wall time of solve_fem
  std::string solver;
};

struct ConvergenceOptions {
  /// Tried in order until converged; steps whose estimated DOF count exceeds max_dofs are skipped.
  std::vector<RefinementStep> steps = {{2, 0}, {2, 1}, {3, 1}, {2, 2}, {3, 2}, {2, 3}};
  double tolerance = 1e-3;  ///< max_n |u_k - u_{k-1}| / max_n |u_k| below this = converged
  long long max_dofs = 1500000;
  bool require_converged = true;  ///< throw SolverError (with the table) when not converged
  FemOptions fem;                 ///< solver settings; degree/refinements are overwritten
  /// Called after each level with its row (progress of a long reference); may be empty.
  std::function<void(const ConvergenceRow&)> on_level;
  /// Called before each level is solved, with its step and estimated DOF count (a level can
  /// take minutes: progress says what is running); may be empty.
  std::function<void(const RefinementStep&, long long estimated_dofs)> on_start;
};


struct ConvergedReference {
  FemSolution solution;  ///< the finest solution computed (the reference)
  std::vector<ConvergenceRow> table;
  bool converged = false;
  double final_change = -1;
  std::string table_text() const;  ///< human-readable table
};

/// Refines along options.steps until the sampled displacements change by less than tolerance;
/// never returns an unconverged field silently (converged = false, or SolverError when
/// require_converged). The last row's solution is returned.
ConvergedReference converged_reference(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& sample_points,
                                       const ConvergenceOptions& options = {});

/// The lowest natural modes of the reference (K phi = omega^2 M phi, consistent mass of Q_p,
/// density problem.material.rho), the Dirichlet DOFs held at zero.
struct FemModes {
  Eigen::VectorXd omega2;        ///< #modes eigenvalues, (rad/s)^2, ascending
  Eigen::VectorXd frequency_hz;  ///< #modes sqrt(omega^2) / (2 pi), Hz
  /// One #P by 3 matrix per mode: the M-normalised shape (phi^T M phi = 1, kg^-1/2) at each
  /// sample point; each mode's largest-magnitude DOF is positive.
  std::vector<Eigen::MatrixX3d> shapes_at_points;
  /// The static response to the problem's body loads (gravity, body_force; surface tractions
  /// and point loads are not included): #P by 3 K^-1 f at each sample point, m.
  Eigen::MatrixX3d static_at_points;
  Eigen::VectorXd participation;  ///< #modes phi_k^T f for the same body loads, N kg^-1/2
  long long dofs = 0;
  long long cells = 0;
  int degree = 1;
  int refinements = 0;
  int iterations = 0;  ///< ARPACK iterations
  double seconds = 0;  ///< wall time
  std::string solver;  ///< "arpack-shift-invert/cholmod"
};

/// The `modes` lowest modes by ARPACK shift-invert Lanczos (deal.II's ArpackSolver) on a
/// CHOLMOD factorization of K, on one rank (options.degree and .refinements;
/// solver settings are not used). Throws InputError for what solve_fem refuses, rho <= 0,
/// modes < 1 or above the free DOFs, distributed = true, and SolverError when ARPACK fails or K
/// is not positive definite (a body no Dirichlet set holds).
FemModes solve_fem_modes(const mesh::Problem& problem, const FemOptions& options, int modes,
                         const Eigen::MatrixX3d& sample_points);

/// Newmark average-acceleration time stepping of the reference (no numerical damping).
struct TransientOptions {
  double dt = 0;         ///< time step, s (> 0)
  int steps = 0;         ///< number of steps
  int record_every = 1;  ///< sample the points every this many steps (and at t = 0)
  bool energy = true;    ///< compute the energies at the recorded steps (two matrix products)
};

struct FemTransient {
  Eigen::VectorXd time;         ///< #R recorded times, s, t = 0 first
  Eigen::MatrixXd u_at_points;  ///< #R by 3P: displacement (x, y, z) of each sample point, m
  /// #R total energy 1/2 v'Mv + 1/2 u'Ku - f'u, J: constant up to round-off (the scheme
  /// conserves it for this linear, undamped system).
  Eigen::VectorXd energy;          ///< (empty unless TransientOptions::energy)
  Eigen::VectorXd strain_energy;  ///< #R 1/2 u'Ku, J (empty unless TransientOptions::energy)
  long long dofs = 0;
  int degree = 1;
  int refinements = 0;
  double seconds = 0;
};

/// The response from rest to the problem's body loads (gravity, body_force) applied at t = 0
/// and held: M a + K u = f, consistent mass, Dirichlet sets held at zero, Newmark average
/// acceleration with one CHOLMOD factorization of K + 4 M / dt^2. Throws InputError for what
/// solve_fem refuses, rho <= 0, dt <= 0, surface tractions or point loads, a non-zero Dirichlet
/// value, distributed = true.
FemTransient solve_fem_transient(const mesh::Problem& problem, const FemOptions& options,
                                 const TransientOptions& transient,
                                 const Eigen::MatrixX3d& sample_points);

/// The response from rest to the body loads of `modes` applied at t = 0 and held, exact in time
/// for the semi-discrete system M a + K u = f, by mode acceleration on the first `n` modes (all
/// when n < 0): u(t) = K^-1 f - sum_k phi_k (phi_k^T f / omega_k^2) cos(omega_k t). The modes
/// left out respond quasi-statically (their static part is kept), so the truncation error is
/// the oscillating part of the omitted modes only. #T by 3P, (x, y, z) of each sample point, m.
Eigen::MatrixXd mode_acceleration_history(const FemModes& modes, const Eigen::VectorXd& times,
                                          int n = -1);

/// One step of a converged transient reference: Q_p, r refinements, the `modes` lowest modes.
struct TransientStep {
  int degree = 2;
  int refinements = 0;
  int modes = 48;
};
struct TransientConvergenceRow {
  TransientStep step;
  long long dofs = 0;
  double change = -1;      ///< max |u_k - u_{k-1}| / max |u_k| over the histories (-1 first)
  double truncation = -1;  ///< max |u_n - u_{n/2}| / max |u_n|: the modes' truncation estimate
  double highest_hz = 0;   ///< frequency of the highest mode kept, Hz
  double seconds = 0;
};
struct ConvergedTransient {
  FemModes modes;        ///< the finest step's modes: mode_acceleration_history(modes, t)
  FemTransient history;  ///< the finest step's history at the requested times (the reference)
  std::vector<TransientConvergenceRow> table;
  bool converged = false;
  double final_change = -1;      ///< the last step's change in h and p
  double final_truncation = -1;  ///< the last step's truncation estimate
  std::string table_text() const;
};
/// Runs `steps` in order, each a mode-acceleration history at `times` (s, ascending, from 0),
/// until both the change from the previous step and the step's own truncation estimate are
/// below `tolerance`; SolverError with the table if none does and require_converged.
ConvergedTransient converged_transient(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& sample_points,
                                       const Eigen::VectorXd& times,
                                       const std::vector<TransientStep>& steps,
                                       double tolerance, bool require_converged = true);

/// One step of a converged modal reference.
struct ModalConvergenceRow {
  int degree = 0;
  int refinements = 0;
  long long dofs = 0;
  Eigen::VectorXd frequency_hz;
  double change = -1;  ///< max_k |f_k - f_k(previous)| / f_k (-1 for the first row)
  double seconds = 0;
};

struct ConvergedModes {
  FemModes modes;  ///< the finest step's modes (the reference)
  std::vector<ModalConvergenceRow> table;
  bool converged = false;
  double final_change = -1;
  std::string table_text() const;  ///< human-readable table
};

/// Refines along options.steps until the `modes` lowest frequencies change by less than
/// options.tolerance (relative, each mode); options.fem gives the remaining settings. Like
/// converged_reference, never returns an unconverged reference silently.
ConvergedModes converged_modes(const mesh::Problem& problem, int modes,
                               const Eigen::MatrixX3d& sample_points,
                               const ConvergenceOptions& options);

// ---------------------------------------------------------------------------------------------
// Finite strain (docs/finite_strain.md): total Lagrangian hyperelasticity on the same mesh, sets
// and loads. Loads are dead loads (fixed in the reference configuration, as the MSS applies
// them); Dirichlet values are applied with the load factor.

/// A Q_p displacement field on the mesh refined r times, stored cell by cell (serial runs): a
/// coarser level's solution from which nested iteration starts a finer level's Newton.
struct CellwiseField {
  int degree = 0;         ///< p of FE_Q(p)^3
  int refinements = 0;    ///< r: every cell is on level r
  int coarse_cells = 0;   ///< the bricks of the mesh
  int dofs_per_cell = 0;  ///< 3 (p+1)^3, in deal.II's FESystem(FE_Q(p), 3) cell order
  /// coarse_cells 8^r dofs_per_cell displacement values, m: the cell reached from coarse cell c
  /// by the child indices k_1 .. k_r starts at ((c 8^r) + k_1 8^(r-1) + .. + k_r) dofs_per_cell.
  std::vector<double> values;
};

struct FiniteStrainOptions {
  materials::HyperelasticLaw law = materials::HyperelasticLaw::svk;
  int load_steps = 4;         ///< initial equal load increments (>= 1)
  /// A failed increment is halved; increments below 2^-max_halvings of the initial one are
  /// not tried (SolverError). After an increment that converges in <= 6 iterations the next
  /// one doubles, up to the initial size.
  int max_halvings = 10;
  int max_newton_iterations = 25;  ///< per load increment
  /// Newton stops when |R_free| <= newton_rtol max(|s f_ext|, |f_int|), or the increment's
  /// largest entry is below 1e-13 of the mesh's bounding-box diagonal.
  double newton_rtol = 1e-10;
  /// Nested iteration (serial runs): Newton first tries the full load in one increment from
  /// this coarser level's field (interpolated, Dirichlet values imposed); if that fails, the
  /// load stepping above from u = 0. Ignored when it is not on a coarser level of this mesh.
  std::shared_ptr<const CellwiseField> initial_guess;
  /// The attempt from initial_guess gives up after this many iterations (then load stepping):
  /// a start that needs more is cheaper to redo in increments.
  int max_nested_iterations = 8;
  bool keep_field = false;  ///< return the solution as FiniteStrainSolution::field (serial runs)
};

/// One converged load increment.
struct LoadStepReport {
  double load_factor = 0;  ///< s at the end of the increment (1: the full load)
  double increment = 0;    ///< its size
  int newton_iterations = 0;
  int line_search_cuts = 0;  ///< step halvings inside the line searches
  int failures = 0;          ///< failed attempts at this increment before it converged (halved)
  double relative_residual = 0;  ///< |R_free| / max(|s f_ext|, |f_int|) at convergence
  double min_J = 1;              ///< smallest det F at a quadrature point
};

struct FiniteStrainSolution {
  FemSolution fem;  ///< u_at_points, DOFs, timings; solver/iterations of the linear solves
  std::string law;  ///< "svk" | "neo-hookean"
  std::vector<LoadStepReport> steps;
  int newton_iterations = 0;  ///< total over the increments
  int failures = 0;           ///< increments halved after a failed attempt (reported)
  double min_J = 1;           ///< smallest det F at a quadrature point of the solution
  /// |R_free| / scale after each Newton iteration of the last increment (quadratic convergence).
  std::vector<double> last_residuals;
  bool from_initial_guess = false;  ///< converged in one increment from options.initial_guess
  std::shared_ptr<const CellwiseField> field;  ///< with options.keep_field, on one rank
};

/// Static equilibrium at finite strain: R(u) = int P(F) : Grad N dV - f_ext = 0, F = I + Grad u,
/// P from options.law (materials/hyperelastic.hpp), by Newton with a backtracking line search
/// (the full step first, halved while an element inverts (det F <= 0) or the residual grows)
/// on load increments that are halved when Newton fails and reported in `steps`. The linear
/// solves use the static path's solvers (options.solver). Same inputs, evaluation and .vtu
/// (displacement, det F) as solve_fem. Throws what solve_fem throws, InputError for bad
/// finite-strain options, and SolverError naming the load factor, the element and its det F
/// when no admissible increment is left (max_halvings exhausted). Collective when distributed.
FiniteStrainSolution solve_fem_finite_strain(const mesh::Problem& problem,
                                             const FemOptions& options,
                                             const FiniteStrainOptions& finite_strain,
                                             const Eigen::MatrixX3d& sample_points,
                                             const std::string& vtu_path = "");

struct ConvergedFiniteStrain {
  FiniteStrainSolution solution;  ///< the finest solution computed (the reference)
  std::vector<ConvergenceRow> table;
  bool converged = false;
  double final_change = -1;
  std::string table_text() const;
};

/// converged_reference for the finite-strain solve (same steps, tolerance and DOF cap). Each
/// level after the first starts from the previous one's solution (nested iteration).
ConvergedFiniteStrain converged_finite_strain(const mesh::Problem& problem,
                                              const Eigen::MatrixX3d& sample_points,
                                              const ConvergenceOptions& options,
                                              const FiniteStrainOptions& finite_strain);

/// RAII wrapper around deal.II's MPI_InitFinalize (also initialises p4est and Trilinos); create
/// one at the top of main() in programs run under mpirun. One thread per rank.
class MpiSession {
 public:
  MpiSession(int& argc, char**& argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Rank and size in MPI_COMM_WORLD (initialises MPI if needed).
int mpi_rank();
int mpi_size();

}  // namespace mssfem::fem_reference
