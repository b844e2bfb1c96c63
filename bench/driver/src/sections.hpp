#pragma once
// Sections of `mssfem bench` in their own files: each returns its rows.
#include <string>
#include <vector>

namespace mssfem::bench {

struct Figure {
  std::string bench, metric;
  double value = 0;
  std::string unit;
};

/// "dynamics": implicit Euler at 100x the stable step (the lattice multigrid, and UMFPACK) against
/// the explicit step on the gravity-loaded cantilever for equal simulated time, at 32x8x8 (50
/// implicit steps) and 64x16x16 (10; quick: 16x4x4, 3), and the parts of one Newton update at
/// 32x8x8 (dynamics_section.cpp).
std::vector<Figure> bench_dynamics(bool quick);
/// "mss-mc": the mode-corrected brick's per-brick cost and stable time step beside Baudet's
/// (mode_corrected_section.cpp).
std::vector<Figure> bench_mode_corrected(bool quick);
/// "voxelize": the fast voxelizer on CGAL's bunny at about 1e4, 1e5, 1e6 cells (quick: 1e4, 1e5),
/// the brute force at the smallest (not in quick), the log-log slope (voxelize_section.cpp).
std::vector<Figure> bench_voxelize(bool quick);
/// "realtime": examples/lion.prm with rendering and files off (quick: 0.5 s simulated instead
/// of 2): the simulated seconds per wall second (realtime_section.cpp).
std::vector<Figure> bench_realtime_lion(bool quick);

/// "distributed": the distributed MSS on the clamped cube at 32^3, 64^3, 100^3 bricks (quick:
/// 10^3, 16^3), each on 1 and 2 MPI ranks in its own mpirun job: time and its parts, Newton and
/// GMRES iterations, peak memory of the largest rank and of all ranks (distributed_section.cpp).
/// Sizes above max_bricks are not run. Not in the default bench (2.6e5 bricks take about 1.5
/// minutes on 1 and 2 ranks, 1e6 bricks 13 on 2 cores): `mssfem bench --only scaling,distributed`.
std::vector<Figure> bench_distributed(bool quick, long long max_bricks);

}  // namespace mssfem::bench
