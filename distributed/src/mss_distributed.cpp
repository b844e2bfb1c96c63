// The mass-spring models on deal.II's distributed mesh (mss_distributed.hpp): p4est partition of
// the bricks, Q1 vector DoFs, per-brick kernels assembled into Trilinos objects.
#include "mssfem/distributed/mss_distributed.hpp"

#include <Epetra_MultiVector.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>

#include <Teuchos_ParameterList.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "brick_dofs.hpp"
#include "mssfem/mesh/error.hpp"
#include "pvtu_output.hpp"

namespace mssfem::distributed {
namespace {

using namespace dealii;
using detail::dim;
using detail::dirichlet;
using detail::Discretisation;
using detail::Dof;
using detail::external_loads;
using detail::Vector;
using detail::where;
using Matrix = TrilinosWrappers::SparseMatrix;

double peak_rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0;
}

/// R = forces(X + u) + s f_ext with zero rows at the Dirichlet DOFs; u ghosted.
void residual(const mesh::Problem& p, const Discretisation& d,
              const AffineConstraints<double>& fixed, const Vector& u_ghost, const Vector& f_ext,
              double s, Vector& R) {
  R = 0;
  dealii::Vector<double> cell(24);
  std::vector<Dof> idx(24);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const Eigen::Matrix<double, 3, 8> f =
        mss::brick_forces(d.model, static_cast<int>(l), d.positions(p.mesh, l, u_ghost));
    for (unsigned sl = 0; sl < 24; ++sl) {
      cell[sl] = f(sl % 3, sl / 3);
      idx[sl] = d.brick_dofs[l][sl];
    }
    fixed.distribute_local_to_global(cell, idx, R);
  }
  R.compress(VectorOperation::add);
  R.add(s, f_ext);
}

/// K = -d forces / dx with the Dirichlet rows and columns replaced by a diagonal entry.
void tangent(const mesh::Problem& p, const Discretisation& d,
             const AffineConstraints<double>& fixed, const Vector& u_ghost, Matrix& K) {
  K = 0;
  FullMatrix<double> cell(24, 24);
  std::vector<Dof> idx(24);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const mss::BrickTangent Kb =
        mss::brick_tangent(d.model, static_cast<int>(l), d.positions(p.mesh, l, u_ghost));
    for (unsigned r = 0; r < 24; ++r) {
      idx[r] = d.brick_dofs[l][r];
      for (unsigned c = 0; c < 24; ++c) cell(r, c) = Kb(r, c);
    }
    fixed.distribute_local_to_global(cell, idx, K);
  }
  K.compress(VectorOperation::add);
}

/// ML's near-null space at the owned DOFs (mode-major, owned-index order): 3 translations, 3
/// rotations about the mesh centre and, when asked and the mesh has lattice indices, the 3
/// hourglass fields.
std::vector<double> near_null_space(const mesh::Problem& p, const Discretisation& d, bool hourglass,
                                    int& count) {
  const auto& m = p.mesh;
  const Eigen::Vector3d centre =
      0.5 * (m.nodes.colwise().minCoeff() + m.nodes.colwise().maxCoeff()).transpose();
  // Lattice index of each node of an owned brick: its brick's ijk plus the corner's bits.
  std::unordered_map<int, Eigen::Vector3i> lattice;
  bool hg = hourglass && m.ijk.rows() == m.num_bricks();
  if (hg) {
    // The hourglass fields are near-null only for a model whose bricks do not resist them (the
    // 12-edge + 4-diagonal brick; not Van Gelder's tetrahedra): checked at rest on one brick of
    // every rank that has one, and agreed by all.
    int zero_energy = 1;
    if (!d.brick.empty()) {
      const int b = d.brick[0];
      mss::ElementPositions xe;
      Eigen::Matrix<double, 24, 3> z;
      for (int a = 0; a < 8; ++a) {
        xe.col(a) = m.nodes.row(m.bricks(b, a)).transpose();
        const Eigen::Vector3i q =
            m.ijk.row(b).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
        z.middleRows<3>(3 * a) = near_null_modes(Eigen::Vector3d::Zero(), q).rightCols<3>();
      }
      const mss::BrickTangent K = mss::brick_tangent(d.model, 0, xe);
      zero_energy = (K * z).norm() <= 1e-12 * K.norm() * z.norm() ? 1 : 0;
    }
    hg = Utilities::MPI::min(zero_energy, d.comm) == 1;
  }
  if (hg)
    for (size_t l = 0; l < d.brick.size(); ++l)
      for (int a = 0; a < 8; ++a)
        lattice[m.bricks(d.brick[l], a)] =
            m.ijk.row(d.brick[l]).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
  count = hg ? 9 : 6;
  const size_t n_local = d.owned.n_elements();
  std::vector<double> modes(static_cast<size_t>(count) * n_local, 0.0);
  for (const auto& [n, dof] : d.dof_of_node) {
    if (!d.owned.is_element(dof[0])) continue;
    const Eigen::Matrix<double, 3, 9> z = near_null_modes(
        m.nodes.row(n).transpose() - centre, hg ? lattice.at(n) : Eigen::Vector3i::Zero());
    for (size_t c = 0; c < 3; ++c) {
      const size_t k = d.owned.index_within_set(dof[c]);
      for (size_t j = 0; j < static_cast<size_t>(count); ++j)
        modes[j * n_local + k] = z(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(j));
    }
  }
  return modes;
}

}  // namespace

Eigen::Matrix<double, 3, 9> near_null_modes(const Eigen::Vector3d& X, const Eigen::Vector3i& q) {
  Eigen::Matrix<double, 3, 9> z = Eigen::Matrix<double, 3, 9>::Zero();
  z.leftCols<3>().setIdentity();  // translations
  z.col(3) << 0, -X.z(), X.y();   // rotation about x
  z.col(4) << X.z(), 0, -X.x();   // about y
  z.col(5) << -X.y(), X.x(), 0;   // about z
  for (int c = 0; c < 3; ++c)     // u_c = (-1)^(sum of the other two indices)
    z(c, 6 + c) = ((q((c + 1) % 3) + q((c + 2) % 3)) & 1) ? -1.0 : 1.0;
  return z;
}

namespace {

void check_static_options(const DistributedOptions& o) {
  if (o.load_steps < 1 || !(o.rtol > 0) || o.max_newton < 1 || !(o.gmres_rtol > 0) ||
      o.gmres_restart < 1 || o.max_gmres < 1 || o.smoother_sweeps < 1)
    throw InputError(where() +
                     "options out of range: load_steps, max_newton, gmres_restart, max_gmres "
                     "and smoother_sweeps must be >= 1, rtol and gmres_rtol > 0");
}

/// One solve_static in its phases: the set-up (constructor), the load steps (load_step), each
/// a Newton iteration whose steps (newton_step) assemble the tangent, solve it by GMRES with ML
/// (solve_tangent) and search the line (line_search), and the result (result).
class StaticSolve {
 public:
  StaticSolve(const mesh::Problem& problem, const BrickModelFactory& make_bricks,
              const DistributedOptions& o);
  void load_step(int step);
  DistributedStaticResult result();

 private:
  /// Newton's iteration within one load step.
  struct Newton {
    int step = 0;                  // the load step, from 1
    double s = 0;                  // its load factor
    double ref = 0;                // the scale of the convergence test, N
    double r = 0, r_previous = 0;  // |R| now and before the last step, N
    double eta = 0;                // the Eisenstat-Walker forcing term
    int it = 0;                    // Newton steps so far
  };
  struct Watch {  // the point before a step taken under the watchdog, and that step
    Vector u, du;
    double r;
  };

  void lap(double& acc);
  double eval(const Vector& uu, double s, Vector& out, bool trial_step = false);
  void build_amg();
  bool newton_step(Newton& n);
  bool solve_tangent(Newton& n);
  double gmres_tolerance(Newton& n) const;
  double line_search(Newton& n, double& alpha, bool& watched);
  void report(const Newton& n, double alpha, bool just_rebuilt) const;

  const mesh::Problem& problem;
  const DistributedOptions& o;
  const std::chrono::steady_clock::time_point t0;
  Discretisation d;
  const std::vector<std::pair<Dof, double>> fixed_values;
  AffineConstraints<double> fixed;  // the Dirichlet DOFs (zero rows in R and K)
  double setup = 0, t_assembly = 0, t_amg = 0, t_gmres = 0;  // s
  std::chrono::steady_clock::time_point t_mark;
  Matrix K;
  Vector f_ext, u, u_ghost, R, du, trial;
  DistributedStaticResult res;
  std::vector<double> modes;  // ML's near-null space
  std::optional<Watch> watch;
  std::unique_ptr<TrilinosWrappers::PreconditionAMG> amg;
  int last_its = 0;
  double rate_at_build = 0, last_rate = 0;
  bool just_built = false;
};

StaticSolve::StaticSolve(const mesh::Problem& problem_, const BrickModelFactory& make_bricks,
                         const DistributedOptions& o_)
    : problem(problem_),
      o(o_),
      t0(std::chrono::steady_clock::now()),
      d(problem, make_bricks),
      fixed_values(dirichlet(problem, d)),
      fixed(d.relevant) {
  for (const auto& [dof, value] : fixed_values) fixed.add_line(dof);
  fixed.close();
  t_mark = std::chrono::steady_clock::now();
  {
    DynamicSparsityPattern dsp(d.relevant);
    DoFTools::make_sparsity_pattern(d.dofs, dsp, fixed, false);
    SparsityTools::distribute_sparsity_pattern(dsp, d.owned, d.comm, d.relevant);
    K.reinit(d.owned, d.owned, dsp, d.comm);
  }  // the pattern's memory is released
  f_ext = external_loads(problem, d, fixed);
  for (Vector* v : {&u, &R, &du, &trial}) v->reinit(d.owned, d.comm);
  u_ghost.reinit(d.owned, d.relevant, d.comm);
  res.ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(d.comm));
  res.dofs = static_cast<long long>(d.dofs.n_dofs());
  modes = near_null_space(problem, d, o.hourglass_modes, res.near_null_space);
  setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t_mark = std::chrono::steady_clock::now();
}

void StaticSolve::lap(double& acc) {
  const auto now = std::chrono::steady_clock::now();
  acc += std::chrono::duration<double>(now - t_mark).count();
  t_mark = now;
}

// |R(uu)| into `out`; a non-finite one is an error, or infinity for a trial step.
double StaticSolve::eval(const Vector& uu, const double s, Vector& out, const bool trial_step) {
  u_ghost = uu;
  residual(problem, d, fixed, u_ghost, f_ext, s, out);
  lap(t_assembly);
  const double r = out.l2_norm();
  if (std::isfinite(r)) return r;
  if (trial_step) return std::numeric_limits<double>::infinity();
  throw SolverError(where() + "the residual is not finite (a brick collapsed or inverted?)");
}

// ML's hierarchy of the current tangent K.
void StaticSolve::build_amg() {
  lap(t_assembly);
  TrilinosWrappers::PreconditionAMG::AdditionalData data;
  data.elliptic = true;
  data.n_cycles = 1;
  data.aggregation_threshold = 1e-4;
  data.smoother_sweeps = static_cast<unsigned>(o.smoother_sweeps);
  data.smoother_type = o.smoother.c_str();
  data.coarse_type = "Amesos-KLU";
  data.output_details = false;
  Teuchos::ParameterList list;
  std::unique_ptr<Epetra_MultiVector> unused_modes;
  data.set_parameters(list, unused_modes, K);
  list.set("PDE equations", 3);
  // Plain aggregation (no prolongator smoothing) unless asked: measured at 64^3 bricks on 2
  // ranks, 32.6 s and 4.0 GiB against 37.5 s and 6.4 GiB smoothed (docs/performance.md).
  if (!o.smoothed_aggregation) list.set("aggregation: damping factor", 0.0);
  list.set("null space: type", "pre-computed");
  list.set("null space: dimension", res.near_null_space);
  list.set("null space: vectors", modes.data());
  amg.reset();  // the old hierarchy's memory first
  amg = std::make_unique<TrilinosWrappers::PreconditionAMG>();
  amg->initialize(K, list);
  ++res.preconditioner_builds;
  just_built = true;
  lap(t_amg);
}

// Newton on R(u) = forces(X + u) + s f_ext = 0 from this step's Dirichlet lift.
void StaticSolve::load_step(const int step) {
  Newton n;
  n.step = step;
  n.s = static_cast<double>(step) / o.load_steps;
  d.model.load_scale = n.s;
  for (const auto& [dof, value] : fixed_values)
    if (d.owned.is_element(dof)) u[dof] = n.s * value;  // Dirichlet lift of this step
  u.compress(VectorOperation::insert);
  n.r = eval(u, n.s, R);
  n.ref = n.s * f_ext.l2_norm() + n.r;
  n.eta = o.gmres_forcing_start;
  n.r_previous = n.r;
  while (n.r > o.rtol * n.ref && newton_step(n)) {
  }
  res.residual = n.r;
}

// One Newton step; false when it stops at the residual's round-off floor.
bool StaticSolve::newton_step(Newton& n) {
  if (n.it++ == o.max_newton) {
    std::ostringstream os;
    os << where() << "Newton did not converge in " << o.max_newton << " iterations at load step "
       << n.step << " of " << o.load_steps << " (|R| = " << n.r << " N, target " << o.rtol * n.ref
       << " N); try more load steps";
    throw SolverError(os.str());
  }
  u_ghost = u;
  tangent(problem, d, fixed, u_ghost, K);
  lap(t_assembly);
  const bool just_rebuilt = solve_tangent(n);
  double alpha = 1;
  bool watched = false;
  const double r_new = line_search(n, alpha, watched);
  ++res.newton_iterations;
  if (!watched && !(r_new < n.r)) {
    // No decrease along the Newton direction: the residual is at its round-off floor when
    // it is already small, else Newton has stalled.
    if (n.r <= 1e-8 * n.ref) return false;
    std::ostringstream os;
    os << where() << "Newton stalled at load step " << n.step << " of " << o.load_steps
       << " (|R| = " << n.r << " N after " << n.it << " iterations, target " << o.rtol * n.ref
       << " N); try more load steps";
    throw SolverError(os.str());
  }
  u = trial;
  n.r_previous = n.r;
  n.r = r_new;
  if (o.on_step && Utilities::MPI::this_mpi_process(d.comm) == 0) report(n, alpha, just_rebuilt);
  return true;
}

// du = K^-1 R by GMRES with ML; true when a hierarchy was built for it. ML's hierarchy is kept
// across Newton steps (and load steps) while GMRES needs at most o.amg_reuse_growth times the
// iterations per decade it needed right after the hierarchy was built; beyond that, or when
// GMRES fails with a kept one, it is rebuilt from this tangent.
bool StaticSolve::solve_tangent(Newton& n) {
  const bool rebuild =
      !amg || o.amg_reuse_growth <= 1 || last_rate > o.amg_reuse_growth * rate_at_build;
  if (rebuild) build_amg();
  bool just_rebuilt = rebuild;
  const double tol = gmres_tolerance(n);
  SolverControl control(static_cast<unsigned>(o.max_gmres), tol * n.r);
  SolverGMRES<Vector>::AdditionalData gd(static_cast<unsigned>(o.gmres_restart) + 2, true);
  du = 0;
  bool solved = false;
  for (int attempt = 0; !solved; ++attempt) {
    try {
      SolverGMRES<Vector> gmres(control, gd);
      gmres.solve(K, du, R, *amg);
      solved = true;
    } catch (const SolverControl::NoConvergence& e) {
      if (attempt == 0 && !rebuild) {  // a kept hierarchy: rebuild it and try once more
        build_amg();
        just_rebuilt = true;
        du = 0;
        continue;
      }
      std::ostringstream os;
      os << where() << "GMRES did not converge in " << o.max_gmres << " iterations (relative "
         << "residual " << e.last_residual / n.r << ", target " << tol << ", " << res.dofs
         << " DOFs)";
      throw SolverError(os.str());
    }
  }
  last_its = static_cast<int>(control.last_step());
  // Iterations per decade of residual reduction (Eisenstat-Walker changes the tolerance).
  last_rate = std::max(last_its, 1) / std::max(1.0, -std::log10(tol));
  if (just_built) rate_at_build = std::max(last_rate, 1.0);
  just_built = false;
  lap(t_gmres);
  res.gmres_per_step.push_back(last_its);
  return just_rebuilt;
}

// GMRES's relative tolerance: o.gmres_rtol, or the Eisenstat-Walker forcing term (as
// mss::solve_static), which updates n.eta.
double StaticSolve::gmres_tolerance(Newton& n) const {
  if (!(o.gmres_forcing_start > 0)) return o.gmres_rtol;
  if (n.it > 1) {
    const double ratio = n.r / n.r_previous, prev = n.eta;
    n.eta = 0.9 * ratio * ratio;
    if (0.9 * prev * prev > 0.1) n.eta = std::max(n.eta, 0.9 * prev * prev);
  }
  n.eta = std::min(n.eta, 0.1);
  return std::max({n.eta, 0.5 * o.rtol * n.ref / n.r, o.gmres_rtol});
}

// The full step under the watchdog, as mss::solve_static's (Chamberlain, Powell, Lemarechal and
// Pedersen 1982): accepted on sufficient decrease against the watched point if any, or as the
// first step of a load step raising |R| at most watchdog_growth times (then watched); else, or
// when the next full step does not improve on the watched point (then restored: u, du, n.r),
// backtracking by halving (at most 10 times). The trial point is left in `trial`, its |R| returned.
double StaticSolve::line_search(Newton& n, double& alpha, bool& watched) {
  trial = u;
  trial.add(1.0, du);
  double r_new = eval(trial, n.s, R, true);
  bool accepted = r_new <= (1 - 1e-4) * (watch ? watch->r : n.r);
  if (accepted) {
    watch.reset();
  } else if (watch) {
    u = watch->u;
    du = watch->du;
    n.r = watch->r;
    watch.reset();
  } else if (o.watchdog_growth > 1 && n.it == 1 && std::isfinite(r_new) &&
             r_new <= o.watchdog_growth * n.r) {
    watch = Watch{u, du, n.r};
    accepted = watched = true;
  }
  for (int halving = 1; !accepted && halving <= 10; ++halving) {
    alpha /= 2;
    trial = u;
    trial.add(alpha, du);
    r_new = eval(trial, n.s, R, true);
    accepted = r_new < (1 - 1e-4 * alpha) * n.r;
  }
  return r_new;
}

void StaticSolve::report(const Newton& n, const double alpha, const bool just_rebuilt) const {
  std::ostringstream os;
  os << "load step " << n.step << ", Newton " << n.it << ": |R| = " << n.r << " N, GMRES "
     << last_its << (just_rebuilt ? " (new ML hierarchy)" : "") << ", step " << alpha << ", "
     << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s";
  o.on_step(os.str());
}

// The nodal displacements, the timings (slowest rank) and memory, and the .pvtu output.
DistributedStaticResult StaticSolve::result() {
  u_ghost = u;
  res.u = d.gather(problem.mesh, u_ghost);
  res.seconds = Utilities::MPI::max(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), d.comm);
  res.setup_seconds = Utilities::MPI::max(setup, d.comm);
  res.assembly_seconds = Utilities::MPI::max(t_assembly, d.comm);
  res.preconditioner_seconds = Utilities::MPI::max(t_amg, d.comm);
  res.gmres_seconds = Utilities::MPI::max(t_gmres, d.comm);
  res.peak_rss_mib = Utilities::MPI::max(peak_rss_mib(), d.comm);
  res.peak_rss_mib_sum = Utilities::MPI::sum(peak_rss_mib(), d.comm);
  if (!o.pvtu_name.empty())  // not timed
    res.pvtu_files = write_pvtu(d.dofs, u_ghost, o.pvtu_directory, o.pvtu_name, d.comm);
  return std::move(res);
}

}  // namespace

DistributedStaticResult solve_static(const mesh::Problem& problem,
                                     const BrickModelFactory& make_bricks,
                                     const DistributedOptions& o) {
  check_static_options(o);
  StaticSolve solve(problem, make_bricks, o);
  for (int step = 1; step <= o.load_steps; ++step) solve.load_step(step);
  return solve.result();
}

DistributedExplicitResult simulate_explicit(const mesh::Problem& problem,
                                            const BrickModelFactory& make_bricks, double dt,
                                            int steps) {
  if (!(dt > 0) || !std::isfinite(dt) || steps < 0)
    throw InputError(where() + "explicit run needs dt > 0 (got " + std::to_string(dt) +
                     " s) and steps >= 0 (got " + std::to_string(steps) + ")");
  if (!(problem.material.rho > 0))
    throw InputError(where() + "explicit dynamics needs a density rho > 0 (got " +
                     std::to_string(problem.material.rho) + " kg/m^3)");
  Discretisation d(problem, make_bricks);
  const auto fixed_values = dirichlet(problem, d);
  AffineConstraints<double> fixed(d.relevant);
  for (const auto& [dof, value] : fixed_values) fixed.add_line(dof);
  fixed.close();
  const Vector f_ext = external_loads(problem, d, fixed);

  // Lumped masses rho V0 / 8 per brick corner (mss::lumped_masses), inverted at the free DOFs.
  Vector minv(d.owned, d.comm);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const double mb = problem.material.rho * mesh::brick_volume(problem.mesh, d.brick[l]) / 8;
    const std::vector<Dof> idx(d.brick_dofs[l].begin(), d.brick_dofs[l].end());
    const std::vector<double> share(24, mb);
    minv.add(idx, share);  // entries of other ranks too: summed by compress(add)
  }
  minv.compress(VectorOperation::add);
  for (const auto g : d.owned) {
    if (fixed.is_constrained(g)) continue;
    if (!(minv[g] > 0))
      throw InputError(where() + "free DOF " + std::to_string(g) + " has no mass");
    minv[g] = 1.0 / minv[g];
  }
  minv.compress(VectorOperation::insert);

  Vector u(d.owned, d.comm), v(d.owned, d.comm), a(d.owned, d.comm),
      u_ghost(d.owned, d.relevant, d.comm);
  for (const auto& [dof, value] : fixed_values)
    if (d.owned.is_element(dof)) u[dof] = value;  // held at X + u_D
  u.compress(VectorOperation::insert);
  auto accel = [&] {  // a = M^-1 (forces(X + u) + f_ext), 0 at the Dirichlet DOFs
    u_ghost = u;
    residual(problem, d, fixed, u_ghost, f_ext, 1.0, a);
    a.scale(minv);
    if (!std::isfinite(a.l2_norm()))
      throw SolverError(where() + "the explicit state is not finite (dt above the stable step?)");
  };
  const auto t0 = std::chrono::steady_clock::now();
  accel();
  for (int n = 0; n < steps; ++n) {  // velocity Verlet, as mss::simulate
    v.add(0.5 * dt, a);
    u.add(dt, v);
    accel();
    v.add(0.5 * dt, a);
  }
  DistributedExplicitResult res;
  res.seconds = Utilities::MPI::max(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), d.comm);
  res.steps = steps;
  res.time = steps * dt;
  res.ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(d.comm));
  u_ghost = u;
  res.u = d.gather(problem.mesh, u_ghost);
  Vector v_ghost(d.owned, d.relevant, d.comm);
  v_ghost = v;
  res.v = d.gather(problem.mesh, v_ghost);
  return res;
}

}  // namespace mssfem::distributed
