// `mssfem bench`, section "realtime": examples/lion.prm (the dragged lion's head) with rendering
// and files off. Timings only here, never in tests.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/drivers/simulate.hpp"
#include "sections.hpp"

namespace mssfem::bench {

std::vector<Figure> bench_realtime_lion(bool quick) {
  std::vector<Figure> out;
  const std::string b = "realtime_lion";
  const std::string prm = std::string(MSSFEM_SOURCE_DIR) + "/examples/lion.prm";
  experiments::SimulateSpec s;
  bool found = std::filesystem::exists(prm);
  if (found) {
    s = experiments::read_simulate_parameters(prm);
    found = std::filesystem::exists(s.surface_file);
  }
  if (!found) {
    std::printf("\n[7] realtime: %s or its surface not found (scripts/setup unpacks it); skipped\n",
                prm.c_str());
    out.push_back({b, "realtime_factor", std::numeric_limits<double>::quiet_NaN(), ""});
    return out;
  }
  s.render = false;
  s.write_series = false;
  if (quick) s.end_time = 0.5;
  std::printf("\n[7] realtime: %s, %g s simulated, rendering and files off\n", prm.c_str(),
              s.end_time);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mssfem_bench_lion_" + std::to_string(getpid()));
  experiments::set_progress_quiet(true);
  const experiments::SimulateResult r = experiments::run_simulation(s, dir.string());
  experiments::set_progress_quiet(false);
  std::filesystem::remove_all(dir);
  const double simulated = r.steps * r.dt;
  out.push_back({b, "bricks", static_cast<double>(r.bricks), ""});
  out.push_back({b, "nodes", static_cast<double>(r.nodes), ""});
  out.push_back({b, "steps", static_cast<double>(r.steps), ""});
  out.push_back({b, "dt", r.dt, "s"});
  out.push_back({b, "simulated_seconds", simulated, "s"});
  out.push_back({b, "wall_seconds", r.simulate_seconds, "s"});
  out.push_back({b, "seconds_per_step", r.simulate_seconds / r.steps, "s"});
  out.push_back({b, "realtime_factor", simulated / r.simulate_seconds, ""});
  return out;
}

}  // namespace mssfem::bench
