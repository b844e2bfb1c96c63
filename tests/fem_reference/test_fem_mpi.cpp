// Run under `mpirun -np 2`: the distributed solution (p4est partition, Trilinos MPI matrix) must
// equal the serial one (each rank solves the same problem alone on MPI_COMM_SELF) to 1e-8
// relative, for the distributed direct (Amesos KLU) and AMG-CG solvers, and every rank must get
// every sampled value. Exit code 0 on success on all ranks.
#include <mpi.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <iostream>

#include "fem_test_util.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"

namespace fr = mssfem::fem_reference;

int main(int argc, char** argv) {
  fr::MpiSession mpi(argc, argv);
  const int rank = fr::mpi_rank(), size = fr::mpi_size();
  int failures = 0;
  try {
    const auto p = fr::testing::cantilever({8, 2, 2});
    const auto pts = fr::testing::free_nodes(p);
    fr::FemOptions o;
    o.degree = 2;
    o.refinements = 1;
    o.solver = fr::FemOptions::Solver::Direct;
    const auto serial = fr::solve_fem(p, o, pts);  // MPI_COMM_SELF on every rank

    o.distributed = true;
    const auto dist_direct = fr::solve_fem(p, o, pts);
    o.solver = fr::FemOptions::Solver::AmgCg;
    o.cg_rtol = 1e-12;
    const auto dist_amg = fr::solve_fem(p, o, pts, "fem_mpi_cantilever.vtu");

    const double d1 = fr::testing::relative_difference(dist_direct.u_at_points, serial.u_at_points);
    const double d2 = fr::testing::relative_difference(dist_amg.u_at_points, serial.u_at_points);
    std::printf(
        "rank %d/%d: %lld DOFs, serial %s, distributed %s diff %.3e, %s (%d its) diff %.3e\n", rank,
        size, serial.dofs, serial.solver.c_str(), dist_direct.solver.c_str(), d1,
        dist_amg.solver.c_str(), dist_amg.iterations, d2);
    if (!(d1 < 1e-8)) ++failures;
    if (!(d2 < 1e-8)) ++failures;
    if (dist_direct.mpi_ranks != size || serial.mpi_ranks != 1) ++failures;
    if (!(serial.max_abs_u > 0)) ++failures;

    // Traction + point load + node-only Dirichlet sets + a nonzero prescribed value, Q1 r1.
    auto bar = fr::testing::tension_bar(2.0);
    bar.sets["corner"] = mssfem::mesh::nodes_where(bar.mesh, [](const Eigen::Vector3d& x) {
      return (x - Eigen::Vector3d(2, 1, 1)).norm() < 1e-9;
    });
    bar.point_loads.push_back({"corner", Eigen::Vector3d(0, 0.01, -0.02)});
    bar.dirichlet[0].value = Eigen::Vector3d(1e-4, 0, 0);
    fr::FemOptions ob;
    ob.refinements = 1;
    ob.solver = fr::FemOptions::Solver::Direct;
    const auto bar_serial = fr::solve_fem(bar, ob, bar.mesh.nodes);
    ob.distributed = true;
    const auto bar_dist = fr::solve_fem(bar, ob, bar.mesh.nodes);
    const double d3 =
        fr::testing::relative_difference(bar_dist.u_at_points, bar_serial.u_at_points);
    std::printf("rank %d/%d: bar with point load, %lld DOFs, distributed diff %.3e\n", rank, size,
                bar_serial.dofs, d3);
    if (!(d3 < 1e-8)) ++failures;

    // Finite strain (SVK) at 160x the cantilever's load, Q2: serial UMFPACK vs distributed
    // KLU and AMG-CG; the Newton tolerance (1e-12 of the force scale) bounds the difference
    // far below the 1e-8 of max |u| asserted.
    auto large = fr::testing::cantilever({8, 2, 2});
    large.material.rho = 2.0;
    fr::FiniteStrainOptions fs;
    fs.newton_rtol = 1e-12;
    fr::FemOptions of;
    of.degree = 2;
    of.solver = fr::FemOptions::Solver::Direct;
    const auto fs_serial = fr::solve_fem_finite_strain(large, of, fs, pts);
    of.distributed = true;
    const auto fs_dist = fr::solve_fem_finite_strain(large, of, fs, pts);
    of.solver = fr::FemOptions::Solver::AmgCg;
    of.cg_rtol = 1e-12;
    const auto fs_amg = fr::solve_fem_finite_strain(large, of, fs, pts);
    const double d4 =
        fr::testing::relative_difference(fs_dist.fem.u_at_points, fs_serial.fem.u_at_points);
    const double d5 =
        fr::testing::relative_difference(fs_amg.fem.u_at_points, fs_serial.fem.u_at_points);
    std::printf("rank %d/%d: finite strain, %lld DOFs, %d Newton its, distributed %s diff %.3e, "
                "%s diff %.3e\n",
                rank, size, fs_serial.fem.dofs, fs_serial.newton_iterations,
                fs_dist.fem.solver.c_str(), d4, fs_amg.fem.solver.c_str(), d5);
    if (!(d4 < 1e-8)) ++failures;
    if (!(d5 < 1e-8)) ++failures;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rank %d: %s\n", rank, e.what());
    ++failures;
  }
  int total = 0;
  MPI_Allreduce(&failures, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  if (rank == 0)
    std::printf("%s (%d failures over %d ranks)\n", total ? "FAILED" : "PASSED", total, size);
  return total == 0 ? 0 : 1;
}
