#pragma once
// The mass-spring models on deal.II's distributed mesh: the study's bricks become the coarse
// cells of a parallel::distributed::Triangulation (p4est partitions them over MPI_COMM_WORLD),
// the nodes carry Q1 vector DoFs, and each rank assembles the per-brick kernels
// (mss/brick_kernels.hpp) of the bricks it owns into Trilinos matrices and vectors, exactly as a
// Q1 element is assembled. Dirichlet sets enter through AffineConstraints.
//
// Static: Newton on R(u) = forces(X + u) + s f_ext = 0 (s the load step's factor), each step
// GMRES preconditioned by Trilinos ML with a near-null space of the 6 rigid-body modes and the
// brick lattice's 3 hourglass fields u_x = (-1)^(j+k), u_y = (-1)^(i+k), u_z = (-1)^(i+j)
// (zero-energy fields of the 12-edge + 4-diagonal brick, model.md section 5), with a
// backtracking line search on |R|.
// Explicit: velocity Verlet with the lumped masses, forces of the owned bricks summed across
// ranks (ghost exchange), Dirichlet DOFs held.
//
// Every function is collective over MPI_COMM_WORLD (MPI initialised, e.g. by
// fem_reference::MpiSession) and returns the same result on every rank. This header includes
// neither deal.II nor MPI.
#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/brick_kernels.hpp"

namespace mssfem::distributed {

/// Builds the per-brick model of a set of bricks: called by each rank with a mesh whose nodes
/// are all of the problem's and whose bricks are the ones the rank owns (sizes and ijk rows
/// kept), e.g. [&](const mesh::HexMesh& m) { return mss::make_brick_model(m, material, opt); }.
using BrickModelFactory = std::function<mss::BrickModel(const mesh::HexMesh& owned_bricks)>;

/// The near-null space at one node, columns: 3 translations, 3 rotations about the point from
/// which X is measured (X = rest position - centre, metres), and the 3 hourglass fields at
/// lattice index q (model.md section 5). Row c = displacement component c.
Eigen::Matrix<double, 3, 9> near_null_modes(const Eigen::Vector3d& X, const Eigen::Vector3i& q);

struct DistributedOptions {
  int load_steps = 1;  ///< equal load steps (>= 1)
  /// Newton: |R| <= rtol (s |f_ext| + |R after the Dirichlet lift|), or no further decrease
  /// once |R| is below 1e-8 of that (its round-off floor).
  double rtol = 1e-10;
  int max_newton = 40;  ///< Newton iterations per load step
  /// Watchdog, as mss::StaticOptions's: the first full Newton step of a load step is taken
  /// without the decrease test if it raises |R| at most this factor; the next full step must
  /// pass the test against the point before it (else the iteration goes back there and
  /// backtracks). <= 1: plain backtracking.
  double watchdog_growth = 10;
  double gmres_rtol = 1e-8;  ///< each Newton step's linear solve, relative to |R|
  /// > 0: the Eisenstat-Walker forcing term instead of gmres_rtol, as mss::StaticOptions's
  /// (choice 2, gamma 0.9, alpha 2, safeguarded, started at this value, at most 0.1, no tighter
  /// than half the Newton tolerance asks nor than gmres_rtol).
  double gmres_forcing_start = 0;
  int gmres_restart = 60;
  int max_gmres = 2000;  ///< per Newton step
  /// Keep ML's hierarchy across Newton steps while GMRES needs at most this many times the
  /// iterations per decade of residual reduction it needed after the last build; <= 1: rebuild
  /// at every Newton step.
  double amg_reuse_growth = 3.0;
  /// ML's smoothed aggregation (fewer iterations, about 1.6 times the memory) instead of plain
  /// aggregation.
  bool smoothed_aggregation = false;
  /// ML's smoother on every level but the coarsest, as deal.II's
  /// TrilinosWrappers::PreconditionAMG::AdditionalData::smoother_type names it ("Chebyshev",
  /// "symmetric Gauss-Seidel", "ILU", ...); smoother_sweeps is its degree or sweep count.
  std::string smoother = "Chebyshev";
  int smoother_sweeps = 2;
  /// Called on rank 0 after every Newton step with a one-line report (empty: none).
  std::function<void(const std::string&)> on_step;
  /// Add the 3 hourglass fields to ML's near-null space when they are zero-energy fields of the
  /// model's bricks at rest (the Baudet brick; checked) and the mesh has lattice indices
  /// (mesh.ijk). False: the 6 rigid-body modes only.
  bool hourglass_modes = true;
  /// Non-empty: after the solve, each rank writes the displacement of the bricks it owns, and
  /// its rank as a field constant on each brick, to <pvtu_directory>/<pvtu_name>.<rank>.vtu, and
  /// rank 0 writes the index <pvtu_name>.pvtu (deal.II's DataOut). Rank 0's directory and name are
  /// used on every rank, so the directory must be on a file system the ranks share.
  std::string pvtu_directory, pvtu_name;
};

struct DistributedStaticResult {
  Eigen::MatrixX3d u;               ///< #N by 3 nodal displacements, m (every rank)
  int newton_iterations = 0;        ///< over all load steps
  std::vector<int> gmres_per_step;  ///< GMRES iterations of each Newton step
  int preconditioner_builds = 0;    ///< ML hierarchies built
  double residual = 0;              ///< final |R|, N
  int ranks = 1;
  long long dofs = 0;
  int near_null_space = 0;            ///< vectors given to ML (6 or 9)
  double seconds = 0;                 ///< wall time of the solve, set-up included (slowest rank)
  double setup_seconds = 0;           ///< of which the mesh, partition, DoFs and per-brick model
  double assembly_seconds = 0;        ///< of which residual and tangent assembly
  double preconditioner_seconds = 0;  ///< of which ML's set-up
  double gmres_seconds = 0;           ///< of which GMRES
  double peak_rss_mib = 0;            ///< largest peak resident memory of any rank, MiB
  double peak_rss_mib_sum = 0;        ///< sum over the ranks of their peak resident memory, MiB
  std::string solver = "trilinos-ml-gmres";
  std::vector<std::string> pvtu_files;  ///< the index, then the pieces (names, no directory)
};

/// Static equilibrium of the problem's loads and Dirichlet sets. Throws InputError for bad input
/// (via the factory or mesh::validate) and SolverError when Newton or GMRES does not converge.
DistributedStaticResult solve_static(const mesh::Problem& problem,
                                     const BrickModelFactory& make_bricks,
                                     const DistributedOptions& options = {});

struct DistributedExplicitResult {
  Eigen::MatrixX3d u, v;  ///< #N by 3 displacement (m) and velocity (m/s) at the end (every rank)
  double time = 0;        ///< s
  int steps = 0;
  int ranks = 1;
  double seconds = 0;  ///< wall time of the steps (set-up excluded)
};

/// `steps` velocity-Verlet steps of size dt (s) from rest at the rest configuration under the
/// problem's loads (applied at t = 0 and held), Dirichlet DOFs held at X + u_D; M a = forces(x)
/// + f_ext, M the lumped masses rho V0 / 8 per brick corner (mss::lumped_masses). InputError for
/// dt <= 0, steps < 0, rho = 0 or a free DOF without mass; SolverError on a non-finite state.
DistributedExplicitResult simulate_explicit(const mesh::Problem& problem,
                                            const BrickModelFactory& make_bricks, double dt,
                                            int steps);

}  // namespace mssfem::distributed
