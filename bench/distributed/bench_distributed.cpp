// Timed driver of the distributed MSS (not a ctest; `mssfem bench --only distributed` runs it
// under mpirun): the bench's clamped cube of N^3 bricks (base clamped, shear traction on top,
// E = 1000 Pa, nu = 0.3), Baudet with the `deformation` rule, solved by
// mssfem::distributed::solve_static over every rank. Rank 0 prints one line
// "RESULT {json}" with the figures.
//   mpirun -np 2 bench_distributed 64
#include <cstdio>
#include <cstdlib>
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
  const int N = argc > 1 ? std::atoi(argv[1]) : 0;
  if (N < 1 || N > 400) {
    if (rank == 0) std::fprintf(stderr, "usage: bench_distributed N (bricks per side, 1..400)\n");
    return 2;
  }
  try {
    const mesh::Problem p = clamped_cube(N);
    mssfem::distributed::DistributedOptions o;
    o.gmres_restart = 100;
    o.gmres_forcing_start = 1e-2;  // Eisenstat-Walker, as the bench's serial large solves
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
