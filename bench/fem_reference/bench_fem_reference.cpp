// Timed driver for the deal.II reference on the paper cantilever (0.4 x 0.1 x 0.1 m, 16x4x4
// bricks, clamped at x = 0, gravity): for Q1 and Q2 at growing refinement, assembly and solve
// time, CG iterations and peak memory of UMFPACK vs AMG-CG. Not part of ctest.
//
//   bench_fem_reference [--max-dofs N] [--direct-max-dofs N] [--degrees 1,2,3] [--converge]
//   mpirun --allow-run-as-root -np 2 -x OMP_NUM_THREADS=1 bench_fem_reference --distributed
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/geometry.hpp"

namespace fr = mssfem::fem_reference;
namespace mm = mssfem::mesh;

namespace {
mm::Problem cantilever() {
  mm::Problem p;
  p.mesh = mm::build_hex_mesh(mm::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, {16, 4, 4}));
  p.material = {1000.0, 0.3, 0.0125};
  p.sets["clamp"] = mm::faces_on_plane(p.mesh, 0, 0.0);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  return p;
}

double peak_rss_gb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0 / 1024.0;
  return 0;
}
}  // namespace

int main(int argc, char** argv) {
  fr::MpiSession mpi(argc, argv);
  long long max_dofs = 1500000, direct_max_dofs = 60000;
  std::vector<int> degrees = {1, 2};
  bool distributed = false, converge = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--max-dofs" && i + 1 < argc)
      max_dofs = std::stoll(argv[++i]);
    else if (a == "--direct-max-dofs" && i + 1 < argc)
      direct_max_dofs = std::stoll(argv[++i]);
    else if (a == "--distributed")
      distributed = true;
    else if (a == "--converge")
      converge = true;
    else if (a == "--degrees" && i + 1 < argc) {
      degrees.clear();
      std::stringstream s(argv[++i]);
      for (std::string t; std::getline(s, t, ',');) degrees.push_back(std::stoi(t));
    } else {
      std::fprintf(stderr, "unknown argument '%s'\n", a.c_str());
      return 2;
    }
  }
  const bool root = fr::mpi_rank() == 0;
  const auto p = cantilever();
  const Eigen::MatrixX3d tip = Eigen::RowVector3d(0.4, 0.05, 0.05);
  try {
    if (converge) {
      fr::ConvergenceOptions co;
      co.max_dofs = max_dofs;
      co.fem.solver = fr::FemOptions::Solver::AmgCg;
      co.fem.distributed = distributed;
      co.require_converged = false;
      Eigen::MatrixX3d pts(p.mesh.num_nodes(), 3);
      pts = p.mesh.nodes;
      const auto ref = fr::converged_reference(p, pts, co);
      if (root) std::printf("%s", ref.table_text().c_str());
      return ref.converged ? 0 : 1;
    }
    if (root)
      std::printf("ranks %d\n%-7s %2s %2s %9s %9s %9s %9s %5s %8s %13s\n", fr::mpi_size(), "solver",
                  "p", "r", "DOFs", "setup_s", "assem_s", "solve_s", "its", "peakGB", "tip_uy");
    for (int degree : degrees)
      for (int r = 0; r < 6; ++r) {
        const double est = 3.0 * 16 * 4 * 4 * std::pow(std::pow(2.0, r) * degree + 1, 3);
        if (est > 1.2 * max_dofs) break;
        for (auto solver : {fr::FemOptions::Solver::Direct, fr::FemOptions::Solver::AmgCg}) {
          if (solver == fr::FemOptions::Solver::Direct && est > 1.2 * direct_max_dofs) continue;
          fr::FemOptions o;
          o.degree = degree;
          o.refinements = r;
          o.solver = solver;
          o.distributed = distributed;
          const auto s = fr::solve_fem(p, o, tip);
          if (root)
            std::printf("%-7s %2d %2d %9lld %9.2f %9.2f %9.2f %5d %8.2f %13.6e\n",
                        s.solver.substr(0, 7).c_str(), degree, r, s.dofs, s.setup_s, s.assemble_s,
                        s.solve_s, s.iterations, peak_rss_gb(), s.u_at_points(0, 1));
          std::fflush(stdout);
        }
      }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
