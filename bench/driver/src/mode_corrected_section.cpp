// `mssfem bench`, section "mss-mc". Timings only here, never in tests.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/mode_corrected.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/forces/springs_volume.hpp"
#include "sections.hpp"

namespace mssfem::bench {
namespace {

/// Best of `rounds` timings of f, seconds.
double best_of(int rounds, const std::function<void()>& f) {
  f();  // warm-up
  double best = 1e30;
  for (int r = 0; r < rounds; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    best = std::min(best,
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

/// 2 / omega_max, omega_max^2 the largest eigenvalue of M^-1/2 sym(K) M^-1/2 at rest over the
/// free DOFs, by power iteration to 1e-9 relative change (the symplectic Euler limit without
/// damping; Gershgorin, mss::stable_time_step, bounds it from below).
double stable_dt_power(const mss::ForceModel& model, const std::vector<int>& fixed) {
  const mss::SparseMatrix K = model.tangent(model.rest_positions());
  const mss::SparseMatrix Ks = 0.5 * (K + mss::SparseMatrix(K.transpose()));
  Eigen::VectorXd w(K.rows());  // M^-1/2, 0 at fixed DOFs
  for (Eigen::Index d = 0; d < w.size(); ++d) w(d) = 1.0 / std::sqrt(model.masses()(d / 3));
  for (int d : fixed) w(d) = 0;
  Eigen::VectorXd v = w.cwiseProduct(Eigen::VectorXd::Ones(w.size()) +
                                     0.1 * Eigen::VectorXd::LinSpaced(w.size(), 0, 1));
  double lambda = 0;
  for (int it = 0; it < 20000; ++it) {
    v.normalize();
    const Eigen::VectorXd Av = w.cwiseProduct(Ks * w.cwiseProduct(v));
    const double next = v.dot(Av);
    v = Av;
    if (std::abs(next - lambda) <= 1e-9 * std::abs(next)) {
      lambda = next;
      break;
    }
    lambda = next;
  }
  return 2 / std::sqrt(lambda);
}

}  // namespace

std::vector<Figure> bench_mode_corrected(bool quick) {
  std::vector<Figure> out;
  const int N = quick ? 16 : 48;
  std::printf("\n[5] mss-mc: per-brick forces on a %d^3-brick cube, stable time steps\n", N);
  const std::string b = "mss_mc_cube_" + std::to_string(N);
  const mesh::HexMesh m = mesh::build_hex_mesh(
      mesh::box_grid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Ones(), {N, N, N}));
  const mesh::Material mat{1000.0, 0.3, 1.0};
  auto baudet = mss::make_model(m, mat);
  const models::ModeCorrectedModel mc(m, mat);
  Eigen::VectorXd x = baudet->rest_positions();
  for (Eigen::Index i = 0; i < x.size(); ++i)
    x(i) += 0.01 / N * std::sin(0.37 * static_cast<double>(i));
  const double nb = m.num_bricks();
  const int max_threads = std::max(1, std::min(2, omp_get_num_procs()));
  const int rounds = quick ? 3 : 7;
  volatile double sink = 0;
  for (int threads = 1; threads <= max_threads; ++threads) {
    omp_set_num_threads(threads);
    const std::string th = "_" + std::to_string(threads) + "t";
    const double t_def = best_of(rounds, [&] { sink = baudet->corrective_forces(x)(0); });
    const double t_mc = best_of(rounds, [&] { sink = mc.correction_forces(x)(0); });
    const double t_fb = best_of(rounds, [&] { sink = baudet->forces(x)(0); });
    const double t_fsv = best_of(rounds, [&] { sink = mc.base().forces(x)(0); });
    const double t_fmc = best_of(rounds, [&] { sink = mc.forces(x)(0); });
    out.push_back({b, "deformation_corrective_ns_per_brick" + th, 1e9 * t_def / nb, "ns"});
    out.push_back({b, "mc_correction_ns_per_brick" + th, 1e9 * t_mc / nb, "ns"});
    out.push_back({b, "mc_correction_over_deformation" + th, t_mc / t_def, ""});
    out.push_back({b, "forces_baudet_ns_per_brick" + th, 1e9 * t_fb / nb, "ns"});
    out.push_back({b, "forces_springs_volume_ns_per_brick" + th, 1e9 * t_fsv / nb, "ns"});
    out.push_back({b, "forces_mss_mc_ns_per_brick" + th, 1e9 * t_fmc / nb, "ns"});
    std::printf(
        "  %d thread(s): corrective forces per brick: deformation rule %.1f ns, mss-mc "
        "%.1f ns (%.2fx); all forces: baudet %.1f, springs-volume %.1f, mss-mc %.1f ns\n",
        threads, 1e9 * t_def / nb, 1e9 * t_mc / nb, t_mc / t_def, 1e9 * t_fb / nb, 1e9 * t_fsv / nb,
        1e9 * t_fmc / nb);
  }
  omp_set_num_threads(max_threads);
  // Stable explicit time step 2 / omega_max on the clamped cantilever of the structural study
  // (the Gershgorin bound of mss::stable_time_step is the same for all three here: it sees row
  // sums, not the spectrum).
  const std::string res = quick ? "16x4x4" : "32x8x8";
  const mesh::Problem p = experiments::cantilever_spec(experiments::CommonOptions{}).build(res);
  std::vector<int> fixed;
  for (const auto& kv : mesh::dirichlet_dofs(p)) fixed.push_back(kv.first);
  const std::string bc = "mss_mc_cantilever_" + res;
  const double dt_b = stable_dt_power(*mss::make_model(p.mesh, p.material), fixed);
  const double dt_sv = stable_dt_power(*mss::make_springs_volume_model(p.mesh, p.material), fixed);
  const double dt_mc = stable_dt_power(models::ModeCorrectedModel(p.mesh, p.material), fixed);
  out.push_back({bc, "gershgorin_dt_all_three",
                 mss::stable_time_step(models::ModeCorrectedModel(p.mesh, p.material), fixed),
                 "s"});
  out.push_back({bc, "stable_dt_baudet", dt_b, "s"});
  out.push_back({bc, "stable_dt_springs_volume", dt_sv, "s"});
  out.push_back({bc, "stable_dt_mss_mc", dt_mc, "s"});
  out.push_back({bc, "stable_dt_mss_mc_over_baudet", dt_mc / dt_b, ""});
  std::printf(
      "  stable dt on the %s cantilever: baudet %.4g s, springs-volume %.4g s, mss-mc "
      "%.4g s (%.2fx Baudet's)\n",
      res.c_str(), dt_b, dt_sv, dt_mc, dt_mc / dt_b);
  return out;
}

}  // namespace mssfem::bench
