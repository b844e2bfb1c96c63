// Timed driver (not a ctest): spring + corrective force loop and tangent assembly throughput on
// an n^3 brick grid. Usage: mss_bench_forces [n=40] [repeats=20]. Prints springs/s.
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>

#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mss/forces/force_model.hpp"

int main(int argc, char** argv) {
  using namespace mssfem;
  const int n = argc > 1 ? std::atoi(argv[1]) : 40;
  const int reps = argc > 2 ? std::atoi(argv[2]) : 20;
  const auto m = mesh::build_hex_mesh(
      mesh::box_grid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(n), {n, n, n}));
  for (auto rule : {mss::CorrectiveRule::none, mss::CorrectiveRule::deformation}) {
    mss::ModelOptions mo;
    mo.rule = rule;
    auto model = mss::make_model(m, mesh::Material{1000.0, 0.3, 1.0}, mo);
    Eigen::VectorXd x = model->rest_positions();
    for (Eigen::Index i = 0; i < x.size(); ++i)
      x(i) += 1e-3 * std::sin(0.37 * static_cast<double>(i));
    Eigen::VectorXd f = model->forces(x);  // warm-up
    const auto t0 = std::chrono::steady_clock::now();
    for (int r = 0; r < reps; ++r) f = model->forces(x);
    const auto t1 = std::chrono::steady_clock::now();
    auto K = model->tangent(x);  // first call builds the pattern
    const auto t1b = std::chrono::steady_clock::now();
    double tk = 1e30;  // best of `reps` refills of K (tangent_into: no allocation)
    for (int r = 0; r < reps; ++r) {
      const auto a = std::chrono::steady_clock::now();
      model->tangent_into(x, K);
      tk =
          std::min(tk, std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count());
    }
    const double tf = std::chrono::duration<double>(t1 - t0).count() / reps;
    const double tp = std::chrono::duration<double>(t1b - t1).count();
    std::printf(
        "rule %-11s bricks %d springs %d threads %d: forces %.4f s (%.3g springs/s), "
        "tangent %.4f s (best refill; first, with pattern, %.3f s; %lld nonzeros), |f| %.6e\n",
        mss::to_string(rule).c_str(), m.num_bricks(), model->springs().num_springs(),
        omp_get_max_threads(), tf, model->springs().num_springs() / tf, tk, tp,
        static_cast<long long>(K.nonZeros()), f.norm());
  }
  return 0;
}
