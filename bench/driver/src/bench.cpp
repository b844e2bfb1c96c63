// `mssfem bench`. Timings only here, never in tests.
#include "mssfem/bench/bench.hpp"

#include <malloc.h>
#include <omp.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include "mssfem/bench/clamped_cube.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/results/runtime_info.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/lattice/explicit_stepper.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"
#include "mssfem/solvers/ml_amg.hpp"
#include "sections.hpp"

namespace mssfem::bench {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

struct Row {
  std::string bench, metric;
  double value;
  std::string unit;
};

class Report {
 public:
  void add(const std::string& b, const std::string& m, double v, const std::string& u) {
    rows_.push_back({b, m, v, u});
    std::printf("  %-34s %-28s %14.6g %s\n", b.c_str(), m.c_str(), v, u.c_str());
    std::fflush(stdout);
  }
  const std::vector<Row>& rows() const { return rows_; }

 private:
  std::vector<Row> rows_;
};

std::string read_first(const std::string& path, const std::string& key) {
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key, 0) == 0) {
      const auto p = line.find(':');
      std::string v = p == std::string::npos ? line : line.substr(p + 1);
      v.erase(0, v.find_first_not_of(" \t"));
      return v;
    }
  return "?";
}

/// Resident set now, MiB (VmRSS).
double rss_mib() {
  const std::string v = read_first("/proc/self/status", "VmRSS");
  return v == "?" ? 0.0 : std::stod(v) / 1024.0;
}
/// Returns freed heap to the system and resets the high-water mark to the current resident set
/// (clear_refs 5), so peak_mib() - rss_mib() before a run is that run's own peak.
void reset_peak() {
  malloc_trim(0);
  std::ofstream f("/proc/self/clear_refs");
  f << "5";
}
/// Peak resident set since the last reset_peak(), MiB (VmHWM; getrusage as a fallback).
double peak_mib() {
  const std::string v = read_first("/proc/self/status", "VmHWM");
  if (v != "?") return std::stod(v) / 1024.0;
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return static_cast<double>(ru.ru_maxrss) / 1024.0;
}

std::string env_or(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "(unset)";
}

// ---------------------------------------------------------------- 1. explicit step
/// STREAM triad a = b + s c over 3 x 24M doubles (576 MB, first touched on `threads`
/// threads), bytes counted as 24 per element.
class StreamTriad {
 public:
  explicit StreamTriad(int threads) : threads_(threads), a_(n_), b_(n_), c_(n_) {
    omp_set_num_threads(threads_);
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < n_; ++i) {
      a_[i] = 0;
      b_[i] = 1.0 + 1e-9 * static_cast<double>(i);
      c_[i] = 2.0;
    }
  }
  /// Bytes per second, the best of `passes`.
  double best_of(int passes) {
    omp_set_num_threads(threads_);
    double best = 1e30;
    for (int r = 0; r < passes; ++r) {
      const auto t0 = Clock::now();
      double* pa = a_.data();
      const double* pb = b_.data();
      const double* pc = c_.data();
#pragma omp parallel for schedule(static)
      for (size_t i = 0; i < n_; ++i) pa[i] = pb[i] + 3.0 * pc[i];
      best = std::min(best, since(t0));
    }
    if (a_[n_ / 2] < 0) std::printf("?");
    return 24.0 * static_cast<double>(n_) / best;
  }

 private:
  static constexpr size_t n_ = 24u << 20;
  int threads_;
  std::vector<double> a_, b_, c_;
};

void bench_explicit(const BenchOptions& o, Report& rep) {
  constexpr int kRounds = 5;
  const int N = o.quick ? 32 : 64;
  std::printf("\n[1] explicit symplectic Euler step, %d^3-brick cube\n", N);
  const mesh::HexMesh m = mesh::build_hex_mesh(
      mesh::box_grid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {N, N, N}));
  const std::string b = "explicit_step";
  rep.add(b, "bricks", m.num_bricks(), "");
  rep.add(b, "nodes", m.num_nodes(), "");
  const int max_threads = std::max(1, std::min(2, omp_get_num_procs()));
  double step_seconds[2][2] = {{0, 0}, {0, 0}};  // [springs only, full model][threads - 1]
  for (mss::CorrectiveRule rule : {mss::CorrectiveRule::none, mss::CorrectiveRule::deformation}) {
    mss::ModelOptions mo;
    mo.rule = rule;
    auto model = mss::make_model(m, mesh::Material{1000.0, 0.3, 1.0}, mo);
    const int S = model->springs().num_springs();
    const std::string tag = rule == mss::CorrectiveRule::none ? "" : "_deformation";
    if (rule == mss::CorrectiveRule::none) {
      rep.add(b, "springs", S, "");
    }
    const Eigen::VectorXd X = model->rest_positions();
    Eigen::VectorXd minv(X.size());
    for (Eigen::Index d = 0; d < X.size(); ++d) minv(d) = 1.0 / model->masses()(d / 3);
    const Eigen::VectorXd fext = Eigen::VectorXd::Zero(X.size());
    const double h = 1.0 / N, kmax = model->springs().k.maxCoeff();
    const double dt = 0.05 * std::sqrt(model->masses().minCoeff() / kmax);
    Eigen::VectorXd x0 = X;
    for (Eigen::Index i = 0; i < x0.size(); ++i) x0(i) += 0.01 * h * std::sin(0.37 * i);
    const Eigen::VectorXd v0 = Eigen::VectorXd::Zero(X.size());
    const int steps = o.quick ? 20 : 40;
    for (int threads = 1; threads <= max_threads; ++threads) {
      omp_set_num_threads(threads);
      // The stepper (structure of arrays on this lattice, corrective forces included) after a
      // warm-up step. Springs only: kRounds rounds, each a STREAM triad (best of 3 passes) and
      // then `steps` steps; the fraction is the best round's step against the best triad (the
      // STREAM convention for both), and the per-round fractions' median is printed beside it.
      // Interleaving puts both figures in the same phases of this VM, whose bandwidth drifts.
      const bool springs_only = rule == mss::CorrectiveRule::none;
      const int rounds = kRounds;
      std::optional<StreamTriad> triad;
      if (springs_only) triad.emplace(threads);
      omp_set_num_threads(threads);
      mss::ExplicitStepper stepper(*model, x0, v0, minv, fext);
      stepper.step(dt);
      double best = 1e30, bw = 0;
      std::vector<double> round_fraction;
      for (int r = 0; r < rounds; ++r) {
        const double bw_r = springs_only ? triad->best_of(3) : 0.0;
        omp_set_num_threads(threads);
        const auto t0 = Clock::now();
        stepper.step(dt, steps);
        const double t_r = since(t0) / steps;
        best = std::min(best, t_r);
        bw = std::max(bw, bw_r);
        if (springs_only) round_fraction.push_back(stepper.step_bytes() / t_r / bw_r);
      }
      triad.reset();
      if (!stepper.positions().allFinite()) throw SolverError("bench: explicit step produced NaN");
      const std::string th = "_" + std::to_string(threads) + "t";
      rep.add(b, "seconds_per_step" + tag + th, best, "s");
      step_seconds[springs_only ? 0 : 1][threads - 1] = best;
      rep.add(b, "bricks_per_second" + tag + th, m.num_bricks() / best, "1/s");
      rep.add(b, "springs_per_second" + tag + th, S / best, "1/s");
      if (springs_only) {
        // The one-step call on flat 3N state (MassSpringModel::symplectic_euler_step), for
        // comparison.
        Eigen::VectorXd x = x0, v = v0;
        model->symplectic_euler_step(x, v, dt, minv, fext);
        double flat = 1e30;
        for (int r = 0; r < 3; ++r) {
          const auto t0 = Clock::now();
          for (int s = 0; s < steps; ++s) model->symplectic_euler_step(x, v, dt, minv, fext);
          flat = std::min(flat, since(t0) / steps);
        }
        rep.add(b, "seconds_per_step_flat_state" + th, flat, "s");
        if (threads == 1) rep.add(b, "bytes_per_spring", stepper.step_bytes() / S, "B");
        const double achieved = stepper.step_bytes() / best;
        rep.add(b, "stream_triad" + th, bw / 1e9, "GB/s");
        rep.add(b, "achieved_bandwidth" + th, achieved / 1e9, "GB/s");
        rep.add(b, "bandwidth_fraction" + th, achieved / bw, "");
        std::sort(round_fraction.begin(), round_fraction.end());
        rep.add(b, "bandwidth_fraction_round_median" + th,
                round_fraction[round_fraction.size() / 2], "");
        if (threads == max_threads) rep.add(b, "bandwidth_fraction", achieved / bw, "");
      }
    }
  }
  // The full model (springs and the `deformation` rule's corrective forces) in one sweep.
  const std::string bf = "explicit_step_full";
  for (int t = 1; t <= max_threads; ++t) {
    const std::string th = "_" + std::to_string(t) + "t";
    rep.add(bf, "seconds_per_step" + th, step_seconds[1][t - 1], "s");
    rep.add(bf, "bricks_per_second" + th, m.num_bricks() / step_seconds[1][t - 1], "1/s");
    rep.add(bf, "ratio_to_springs_only" + th, step_seconds[1][t - 1] / step_seconds[0][t - 1], "");
  }
  rep.add(bf, "ratio_to_springs_only",
          step_seconds[1][max_threads - 1] / step_seconds[0][max_threads - 1], "");
  omp_set_num_threads(max_threads);
}

// ---------------------------------------------------------------- 2. static
Eigen::MatrixX3d node_points(const mesh::Problem& p) {
  return p.mesh.nodes;
}

/// Rest coordinates of each free DOF's node (#free x 3), for the AMG near-null space.
Eigen::MatrixX3d free_dof_positions(const mesh::Problem& p) {
  const std::map<int, double> dir = mesh::dirichlet_dofs(p);
  std::vector<int> free;
  for (int d = 0; d < 3 * p.mesh.num_nodes(); ++d)
    if (!dir.count(d)) free.push_back(d);
  Eigen::MatrixX3d pos(static_cast<Eigen::Index>(free.size()), 3);
  for (size_t i = 0; i < free.size(); ++i)
    pos.row(static_cast<Eigen::Index>(i)) = p.mesh.nodes.row(free[i] / 3);
  return pos;
}

/// Inexact Newton: GMRES(restart) on the exact tangent with Eisenstat-Walker tolerances,
/// preconditioned by one V-cycle: ML AMG's of the symmetric part at the first iterate (the
/// hierarchy is kept), the lattice multigrid's of the tangent itself, rebuilt at every
/// iteration (solve_static's rule for an unsymmetric tangent).
mss::StaticOptions vcycle_newton_options(mss::LinearSolver linear, int restart) {
  mss::StaticOptions so;
  so.linear = linear;
  so.gmres_restart = restart;
  so.gmres_forcing_start = 1e-2;
  so.gmres_max_iterations = 3000;
  so.gmres_refactor_iterations = so.gmres_max_iterations;
  return so;
}

/// The V-cycle of ML AMG.
mss::StaticOptions amg_options(const mesh::Problem& p) {
  mss::StaticOptions so = vcycle_newton_options(mss::LinearSolver::external, 50);
  so.external = solvers::make_ml_amg_vcycle(free_dof_positions(p));
  return so;
}

/// The V-cycle of the lattice multigrid (mss/multigrid.hpp).
mss::StaticOptions mg_options(int restart = 50) {
  return vcycle_newton_options(mss::LinearSolver::multigrid, restart);
}

/// The MSS static solvers compared: CHOLMOD (the default), ML AMG and the lattice multigrid.
enum class MssSolver { direct, amg, mg };

/// Default model (Baudet, `deformation` rule), Newton to rtol 1e-10; wall time including the
/// model build and the CHOLMOD analysis and factors, the AMG or the multigrid hierarchy.
double time_mss_static(const mesh::Problem& p, MssSolver s, mss::StaticResult* out) {
  const auto t0 = Clock::now();
  *out = s == MssSolver::amg  ? mss::solve_static(p, {}, amg_options(p))
         : s == MssSolver::mg ? mss::solve_static(p, {}, mg_options())
                              : mss::solve_static(p);
  return since(t0);
}

void bench_static(const BenchOptions& o, Report& rep) {
  constexpr int kRepeats = 3;
  experiments::CommonOptions co;
  struct Case {
    std::string name, res, coarse;
    experiments::StructuralSpec spec;
  };
  std::vector<Case> cases = {
      {"shear_beam", o.quick ? "8x8x24" : "16x16x48", "2x2x6", experiments::shear_beam_spec(co)},
      {"cantilever", o.quick ? "16x4x4" : "32x8x8", "4x1x1", experiments::cantilever_spec(co)}};
  for (const Case& c : cases) {
    const std::string b = "static_" + c.name + "_" + c.res;
    std::printf("\n[2] static equilibrium: %s\n", b.c_str());
    const mesh::Problem p = c.spec.build(c.res);
    rep.add(b, "dofs", 3.0 * p.mesh.num_nodes(), "");
    mss::StaticResult r;
    double t_mss = 1e300;
    for (const MssSolver s : {MssSolver::direct, MssSolver::amg, MssSolver::mg}) {
      // Development shortcuts.
      if (s == MssSolver::direct && std::getenv("MSSFEM_BENCH_NO_DIRECT")) continue;
      if (s == MssSolver::amg && std::getenv("MSSFEM_BENCH_NO_AMG")) continue;
      if (s == MssSolver::mg && std::getenv("MSSFEM_BENCH_NO_MG")) continue;
      mss::StaticResult ra;
      time_mss_static(p, s, &ra);  // warm-up (page faults, OpenBLAS threads)
      double t = 1e300;            // best of kRepeats: this VM's timings vary by +-20 %
      for (int k = 0; k < kRepeats; ++k) t = std::min(t, time_mss_static(p, s, &ra));
      int its = 0;
      for (int i : ra.iterations) its += i;
      const std::string tag = s == MssSolver::amg  ? "mss_amg_"
                              : s == MssSolver::mg ? "mss_mg_"
                                                   : "mss_direct_";
      rep.add(b, tag + "seconds", t, "s");
      rep.add(b, tag + "newton_iterations", its, "");
      rep.add(b, tag + "linear_iterations", ra.linear_iterations, "");
      std::printf("  MSS linear solver: %s; |r| history:", ra.linear_solver.c_str());
      for (const auto& h : ra.residuals)
        for (double v : h) std::printf(" %.3g", v);
      std::printf("\n");
      if (t < t_mss) {
        t_mss = t;
        r = ra;
      }
    }
    rep.add(b, "mss_seconds", t_mss, "s");            // the fastest of the three
    if (std::getenv("MSSFEM_BENCH_NO_Q1")) continue;  // development shortcut
    fem_reference::FemOptions fo;
    fo.degree = 1;
    const Eigen::MatrixX3d pts = p.mesh.nodes.topRows(1);
    fem_reference::solve_fem(p, fo, pts);  // warm-up
    fem_reference::FemSolution q1;
    double t_q1 = 1e300;  // best of kRepeats, as the MSS
    for (int k = 0; k < kRepeats; ++k) {
      fem_reference::FemSolution q = fem_reference::solve_fem(p, fo, pts);
      const double t = q.setup_s + q.assemble_s + q.solve_s;
      if (t < t_q1) {
        t_q1 = t;
        q1 = std::move(q);
      }
    }
    rep.add(b, "q1_seconds", t_q1, "s");
    rep.add(b, "q1_dofs", static_cast<double>(q1.dofs), "");
    std::printf("  Q1 solver: %s (%d iterations)\n", q1.solver.c_str(), q1.iterations);
    rep.add(b, "mss_over_q1_time", t_mss / t_q1, "");
    if (std::getenv("MSSFEM_BENCH_NO_REFERENCE")) continue;  // development shortcut
    fem_reference::ConvergenceOptions cvo;
    cvo.require_converged = false;
    const auto t0 = Clock::now();
    const fem_reference::ConvergedReference ref =
        fem_reference::converged_reference(c.spec.build(c.coarse), node_points(p), cvo);
    const double t_ref = since(t0);
    rep.add(b, "reference_seconds", t_ref, "s");
    rep.add(b, "reference_dofs", static_cast<double>(ref.solution.dofs), "");
    rep.add(b, "reference_over_mss_time", t_ref / t_mss, "");
    const double umax = ref.solution.u_at_points.rowwise().norm().maxCoeff();
    rep.add(b, "mss_max_error_over_max_u",
            (r.displacements - ref.solution.u_at_points).rowwise().norm().maxCoeff() / umax, "");
  }
}

// ---------------------------------------------------------------- 3. scaling
void bench_scaling(const BenchOptions& o, Report& rep) {
  std::printf("\n[3] static solve of a clamped cube (base clamped, shear traction on top)\n");
  std::vector<int> sizes = {10, 16, 22, 32, 46, 64, 100};
  if (o.quick) sizes = {10, 16, 22};
  std::vector<double> lx, ly;
  const double ram_mib = static_cast<double>(sysconf(_SC_PHYS_PAGES)) *
                         static_cast<double>(sysconf(_SC_PAGE_SIZE)) / (1 << 20);
  // Peak memory per DOF of the last multigrid size, measured. It grows linearly with the DOFs
  // (the assembled tangent has 81 nonzeros per row: each corrective element couples its 8
  // corners), so the next size's need is extrapolated from it; a size that would not fit in
  // 85 % of the RAM is refused (and the estimate recorded) rather than swapped or killed. (From
  // 64^3 the estimate for 1e6 bricks is 15,750 MiB; that solve measured 15,790 MiB.)
  // GMRES restart 100: with ML AMG the last Newton steps at 1e6 bricks needed 90 to 130
  // iterations, and a restart at 60 stalled them (the multigrid needs about 176 in all 4).
  double mib_per_dof = 0;
  bool ran_1e6 = false;
  for (int N : sizes) {
    if (static_cast<long long>(N) * N * N > o.max_scaling_bricks) continue;
    const double dofs = 3.0 * (N + 1) * (N + 1) * (N + 1);
    if (mib_per_dof * dofs > 0.85 * ram_mib) {
      const std::string b = "scaling_" + std::to_string(N * N * N) + "_bricks";
      std::printf("  %s: not run, estimated peak %.0f MiB > 85%% of %.0f MiB RAM\n", b.c_str(),
                  mib_per_dof * dofs, ram_mib);
      rep.add(b, "estimated_peak_rss_not_run", mib_per_dof * dofs, "MiB");
      continue;
    }
    reset_peak();
    const double rss0 = rss_mib();
    const auto t0 = Clock::now();
    const mesh::Problem p = clamped_cube(N);
    const bool direct = N <= 22;
    const mss::StaticOptions so = direct ? mss::StaticOptions{} : mg_options(100);
    const mss::StaticResult r = mss::solve_static(p, {}, so);
    const double t = since(t0);
    const double mem = peak_mib();
    int its = 0;
    for (int i : r.iterations) its += i;
    const long long nb = p.mesh.num_bricks();
    const std::string b = "scaling_" + std::to_string(nb) + "_bricks";
    rep.add(b, "seconds", t, "s");
    rep.add(b, "dofs", 3.0 * p.mesh.num_nodes(), "");
    rep.add(b, "newton_iterations", its, "");
    rep.add(b, "factorizations", r.factorizations, "");
    // GMRES iterations plus the external solver's inner iterations (one per V-cycle).
    if (!direct) rep.add(b, "gmres_plus_vcycles", r.linear_iterations, "");
    rep.add(b, "peak_rss", mem, "MiB");
    rep.add(b, "peak_rss_increase", mem - rss0, "MiB");  // this solve's own memory
    std::printf("  solver: %s\n", r.linear_solver.c_str());
    if (N == 100) {
      rep.add("scaling_1e6_bricks", "seconds", t, "s");
      ran_1e6 = true;
    }
    if (!direct) mib_per_dof = (mem - rss0) / (3.0 * p.mesh.num_nodes());
    lx.push_back(std::log(static_cast<double>(nb)));
    ly.push_back(std::log(t));
  }
  if (!ran_1e6) rep.add("scaling_1e6_bricks", "seconds", std::nan(""), "s");  // not run
  if (lx.size() >= 2) {
    const double n = static_cast<double>(lx.size());
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (size_t i = 0; i < lx.size(); ++i) {
      sx += lx[i];
      sy += ly[i];
      sxx += lx[i] * lx[i];
      sxy += lx[i] * ly[i];
    }
    rep.add("scaling", "loglog_slope_time_vs_bricks", (n * sxy - sx * sy) / (n * sxx - sx * sx),
            "");
  }
}

/// Every section but "distributed" runs by default; --only names the ones to run.
bool wanted(const BenchOptions& o, const std::string& s) {
  if (o.only.empty()) return s != "distributed";
  return std::find(o.only.begin(), o.only.end(), s) != o.only.end();
}

}  // namespace

void run_bench(const BenchOptions& o) {
  const auto t0 = Clock::now();
  char host[256] = {};
  gethostname(host, sizeof host - 1);
  std::ostringstream hdr;
  hdr << "machine: " << host << ", nproc " << sysconf(_SC_NPROCESSORS_ONLN) << ", "
      << read_first("/proc/cpuinfo", "model name") << ", "
      << std::llround(static_cast<double>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGE_SIZE) /
                      (1 << 30))
      << " GiB\n";
  hdr << "commit: " << experiments::commit_id() << "\n";
  hdr << "BLAS: " << experiments::blas_library() << "\n";
  hdr << "OMP_NUM_THREADS=" << env_or("OMP_NUM_THREADS")
      << " OPENBLAS_NUM_THREADS=" << env_or("OPENBLAS_NUM_THREADS") << ", OpenMP max threads "
      << omp_get_max_threads() << "\n";
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3)
    hdr << "load average at start: " << load[0] << " " << load[1] << " " << load[2] << "\n";
  std::printf("mssfem bench%s\n%s", o.quick ? " --quick" : "", hdr.str().c_str());
  Report rep;
  if (wanted(o, "explicit")) bench_explicit(o, rep);
  if (wanted(o, "static")) bench_static(o, rep);
  if (wanted(o, "dynamics"))
    for (const Figure& f : bench_dynamics(o.quick)) rep.add(f.bench, f.metric, f.value, f.unit);
  if (wanted(o, "scaling")) bench_scaling(o, rep);
  if (wanted(o, "mss-mc"))
    for (const Figure& f : bench_mode_corrected(o.quick))
      rep.add(f.bench, f.metric, f.value, f.unit);
  if (wanted(o, "voxelize"))
    for (const Figure& f : bench_voxelize(o.quick)) rep.add(f.bench, f.metric, f.value, f.unit);
  if (wanted(o, "realtime"))
    for (const Figure& f : bench_realtime_lion(o.quick))
      rep.add(f.bench, f.metric, f.value, f.unit);
  if (wanted(o, "distributed"))
    for (const Figure& f : bench_distributed(o.quick, o.max_scaling_bricks)) rep.add(f.bench, f.metric, f.value, f.unit);
  if (getloadavg(load, 3) == 3)
    hdr << "load average at end: " << load[0] << " " << load[1] << " " << load[2] << "\n";
  rep.add("bench", "total_seconds", since(t0), "s");
  std::filesystem::create_directories(o.out);
  write_atomically(o.out + "/bench.csv", [&](std::ostream& csv) {
    csv << "benchmark,metric,value,unit\n";
    for (const Row& r : rep.rows()) {
      char v[64];
      std::snprintf(v, sizeof v, "%.6g", r.value);
      csv << r.bench << "," << r.metric << "," << v << "," << r.unit << "\n";
    }
  });
  write_atomically(o.out + "/bench.md", [&](std::ostream& md) {
    md << "# mssfem bench" << (o.quick ? " (--quick)" : "") << "\n\n";
    std::istringstream h(hdr.str());
    for (std::string line; std::getline(h, line);) md << "- " << line << "\n";
    md << "\n| benchmark | metric | value | unit |\n|---|---|---:|---|\n";
    for (const Row& r : rep.rows()) {
      char v[64];
      std::snprintf(v, sizeof v, "%.4g", r.value);
      md << "| " << r.bench << " | " << r.metric << " | " << v << " | " << r.unit << " |\n";
    }
  });
  std::printf("\nwrote %s/bench.csv and %s/bench.md (%.1f s)\n", o.out.c_str(), o.out.c_str(),
              since(t0));
}

}  // namespace mssfem::bench
