// `mssfem bench`, section "distributed": the distributed MSS (mssfem::distributed) on the bench's
// clamped cube at three sizes, on 1 and 2 MPI ranks, each run a separate `mpirun -np k
// bench_distributed N` (bench/distributed/). Timings only here, never in tests.
#include <malloc.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sections.hpp"

namespace mssfem::bench {
namespace {

/// The RESULT line of one `mpirun -np ranks bench_distributed N`, or null on failure. The child
/// gets a clean environment (this process is itself an MPI singleton: its Open MPI variables
/// must not reach the new job).
nlohmann::json run_job(const std::string& exe, int ranks, int N) {
  std::string env = "env -i";
  for (const char* keep : {"PATH", "HOME", "LD_LIBRARY_PATH", "TMPDIR", "OPENBLAS_NUM_THREADS"})
    if (const char* v = std::getenv(keep)) env += std::string(" ") + keep + "='" + v + "'";
  const std::string cmd = env + " OMP_NUM_THREADS=1 " + MSSFEM_MPIRUN +
                          " --allow-run-as-root --oversubscribe -np " + std::to_string(ranks) +
                          " -x OMP_NUM_THREADS '" + exe + "' " + std::to_string(N) + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return nullptr;
  nlohmann::json result;
  std::array<char, 65536> line{};
  std::string tail;
  while (std::fgets(line.data(), static_cast<int>(line.size()), pipe)) {
    const std::string l(line.data());
    if (l.rfind("RESULT ", 0) == 0)
      result = nlohmann::json::parse(l.substr(7), nullptr, /*allow_exceptions=*/false);
    else
      tail = l;
  }
  const int status = pclose(pipe);
  if (status != 0 || result.is_discarded() || result.is_null()) {
    std::printf("  np %d, %d^3: failed (status %d): %s", ranks, N, status, tail.c_str());
    return nullptr;
  }
  return result;
}

/// MemAvailable of /proc/meminfo, MiB (the physical memory if it cannot be read).
double available_mib() {
  FILE* f = std::fopen("/proc/meminfo", "r");
  char line[256];
  double kb = 0;
  while (f && std::fgets(line, sizeof line, f))
    if (std::sscanf(line, "MemAvailable: %lf kB", &kb) == 1) break;
  if (f) std::fclose(f);
  if (kb > 0) return kb / 1024;
  return static_cast<double>(sysconf(_SC_PHYS_PAGES)) *
         static_cast<double>(sysconf(_SC_PAGE_SIZE)) / (1 << 20);
}

}  // namespace

std::vector<Figure> bench_distributed(bool quick, long long max_bricks) {
  std::vector<Figure> out;
  const std::filesystem::path exe =
      std::filesystem::read_symlink("/proc/self/exe").parent_path() / "bench_distributed";
  std::printf(
      "\n[8] distributed MSS (deal.II p4est mesh, Trilinos ML + GMRES) on the clamped "
      "cube, 1 and 2 MPI ranks\n");
  if (!std::filesystem::exists(exe)) {
    std::printf("  %s not built; skipped\n", exe.c_str());
    out.push_back({"distributed_1e6_bricks", "seconds_np2", std::nan(""), "s"});
    return out;
  }
  // The jobs need the memory this process freed (the scaling section's solves): give it back,
  // and size the runs by what is available now.
  malloc_trim(0);
  const double ram_mib = available_mib();
  const std::vector<int> sizes = quick ? std::vector<int>{10, 16} : std::vector<int>{32, 64, 100};
  std::array<double, 3> seconds_1e6 = {std::nan(""), std::nan(""), std::nan("")};
  double mib_per_dof = 0;  // all ranks together, the most of the last size run
  for (int N : sizes) {
    const long long nb = static_cast<long long>(N) * N * N;
    if (nb > max_bricks) continue;
    const double dofs = 3.0 * (N + 1) * (N + 1) * (N + 1);
    const std::string b = "distributed_" + std::to_string(nb) + "_bricks";
    const double estimate = mib_per_dof;  // from the last size (fixed costs weigh less there)
    mib_per_dof = 0;
    for (int ranks : {1, 2}) {
      const std::string tag = "_np" + std::to_string(ranks);
      // Sizes whose memory (extrapolated per DOF from the last one, plus 10 %) would not fit in
      // 85 % of the available memory are not run; the estimate is recorded.
      if (1.1 * estimate * dofs > 0.85 * ram_mib) {
        out.push_back({b, "estimated_peak_rss_not_run" + tag, 1.1 * estimate * dofs, "MiB"});
        continue;
      }
      const nlohmann::json r = run_job(exe.string(), ranks, N);
      if (r.is_null()) {
        out.push_back({b, "seconds" + tag, std::nan(""), "s"});
        continue;
      }
      const double newton = r["newton_iterations"].get<double>();
      const double gmres = r["gmres_iterations"].get<double>();
      out.push_back({b, "seconds" + tag, r["seconds"].get<double>(), "s"});
      out.push_back({b, "setup_seconds" + tag, r["setup_seconds"].get<double>(), "s"});
      out.push_back({b, "assembly_seconds" + tag, r["assembly_seconds"].get<double>(), "s"});
      out.push_back(
          {b, "preconditioner_seconds" + tag, r["preconditioner_seconds"].get<double>(), "s"});
      out.push_back({b, "gmres_seconds" + tag, r["gmres_seconds"].get<double>(), "s"});
      out.push_back({b, "newton_iterations" + tag, newton, ""});
      out.push_back({b, "gmres_iterations" + tag, gmres, ""});
      out.push_back({b, "gmres_per_newton" + tag, gmres / newton, ""});
      out.push_back(
          {b, "preconditioner_builds" + tag, r["preconditioner_builds"].get<double>(), ""});
      out.push_back({b, "seconds_per_newton" + tag,
                     (r["seconds"].get<double>() - r["setup_seconds"].get<double>()) / newton,
                     "s"});
      out.push_back(
          {b, "peak_rss_largest_rank" + tag, r["peak_rss_mib_largest_rank"].get<double>(), "MiB"});
      const double all = r["peak_rss_mib_all_ranks"].get<double>();
      out.push_back({b, "peak_rss_all_ranks" + tag, all, "MiB"});
      out.push_back(
          {b, "kib_per_brick_all_ranks" + tag, all * 1024 / static_cast<double>(nb), "KiB"});
      out.push_back({b, "dofs", r["dofs"].get<double>(), ""});
      mib_per_dof = std::max(mib_per_dof, all / dofs);
      if (N == 100) seconds_1e6[static_cast<size_t>(ranks)] = r["seconds"].get<double>();
    }
  }
  if (!quick) {
    out.push_back({"distributed_1e6_bricks", "seconds_np1", seconds_1e6[1], "s"});
    out.push_back({"distributed_1e6_bricks", "seconds_np2", seconds_1e6[2], "s"});
    out.push_back(
        {"distributed_1e6_bricks", "ratio_np2_over_np1", seconds_1e6[2] / seconds_1e6[1], ""});
  }
  return out;
}

}  // namespace mssfem::bench
