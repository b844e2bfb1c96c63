// Timed driver of the distributed MSS (not a ctest; `mssfem bench --only distributed` runs it
// under mpirun): the bench's clamped cube of N^3 bricks (base clamped, shear traction on top,
// E = 1000 Pa, nu = 0.3), Baudet with the `deformation` rule, solved by
// mssfem::distributed::solve_static over every rank. Rank 0 prints one line
// "RESULT {json}" with the figures.
//   mpirun -np 2 bench_distributed 64
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>

#include "mssfem/bench/clamped_cube.hpp"
#include "mssfem/distributed/mss_distributed.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"

namespace mesh = mssfem::mesh;
using mssfem::bench::clamped_cube;
namespace mss = mssfem::mss;

int main(int argc, char** argv) {
  mssfem::fem_reference::MpiSession session(argc, argv);
  const int rank = mssfem::fem_reference::mpi_rank();
  mssfem::distributed::DistributedOptions o;
  // GMRES(200): at 1e6 bricks the later Newton steps need 150-180 iterations, which GMRES(100)'s
  // restarts stretched to 282 and beyond; deal.II allocates the Krylov vectors only as used.
  o.gmres_restart = 200;
  o.gmres_forcing_start = 1e-2;  // Eisenstat-Walker, as the bench's serial large solves
  int N = 0;
  CLI::App app{"Timed distributed MSS solve of the bench's clamped cube (run under mpirun)"};
  app.add_option("N", N, "Bricks per side")->required()->check(CLI::Range(1, 400));
  // Options for studies of the solver itself (docs/performance.md).
  app.add_option("--amg-reuse-growth", o.amg_reuse_growth, "DistributedOptions::amg_reuse_growth");
  app.add_option("--smoother", o.smoother, "ML smoother (deal.II's smoother_type)");
  app.add_option("--smoother-sweeps", o.smoother_sweeps, "Its degree or sweeps");
  app.add_option("--gmres-rtol", o.gmres_rtol, "Fixed GMRES tolerance (with --forcing-start 0)");
  app.add_option("--forcing-start", o.gmres_forcing_start, "Eisenstat-Walker start (0: off)");
  app.add_option("--gmres-restart", o.gmres_restart, "GMRES restart length");
  app.add_flag("--smoothed-aggregation", o.smoothed_aggregation, "ML smoothed aggregation");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (rank != 0) return e.get_exit_code() == 0 ? 0 : 2;
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  try {
    const mesh::Problem p = clamped_cube(N);
    o.on_step = [](const std::string& line) { std::fprintf(stderr, "  %s\n", line.c_str()); };
    const auto r = mssfem::distributed::solve_static(
        p, [&](const mesh::HexMesh& b) { return mss::make_brick_model(b, p.material); }, o);
    int gmres = 0;
    for (int g : r.gmres_per_step) gmres += g;
    nlohmann::json j = {{"bricks", p.mesh.num_bricks()},
                        {"dofs", r.dofs},
                        {"ranks", r.ranks},
                        {"seconds", r.seconds},
                        {"setup_seconds", r.setup_seconds},
                        {"assembly_seconds", r.assembly_seconds},
                        {"preconditioner_seconds", r.preconditioner_seconds},
                        {"gmres_seconds", r.gmres_seconds},
                        {"newton_iterations", r.newton_iterations},
                        {"gmres_iterations", gmres},
                        {"gmres_per_step", r.gmres_per_step},
                        {"near_null_space", r.near_null_space},
                        {"gmres_restart", o.gmres_restart},
                        {"gmres_rtol", o.gmres_rtol},
                        {"gmres_forcing_start", o.gmres_forcing_start},
                        {"smoother", o.smoother + " " + std::to_string(o.smoother_sweeps)},
                        {"aggregation", o.smoothed_aggregation ? "smoothed" : "plain"},
                        {"preconditioner_builds", r.preconditioner_builds},
                        {"peak_rss_mib_largest_rank", r.peak_rss_mib},
                        {"peak_rss_mib_all_ranks", r.peak_rss_mib_sum},
                        {"max_abs_u", r.u.cwiseAbs().maxCoeff()}};
    if (rank == 0) std::printf("RESULT %s\n", j.dump().c_str());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_distributed (rank %d): %s\n", rank, e.what());
    return 1;
  }
  return 0;
}
