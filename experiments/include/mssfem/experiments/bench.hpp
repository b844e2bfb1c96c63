#pragma once
// `mssfem bench` (issue 6): explicit-step throughput against STREAM, static Newton against a
// deal.II Q1 solve and the converged reference, scaling of the static solve to 1e6 bricks, and
// implicit vs explicit dynamics. Writes <out>/bench.csv and <out>/bench.md.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "mssfem/mss/reduced.hpp"

namespace mssfem::experiments {

struct BenchOptions {
  std::string out = "results";
  bool quick = false;             ///< smaller meshes (smoke test, < 1 minute)
  std::vector<std::string> only;  ///< sections: explicit, static, scaling, dynamics (all if empty)
  /// Largest scaling cube. Sizes whose peak memory (extrapolated from the last one) would
  /// exceed 85 % of RAM are skipped with the estimate recorded.
  int max_scaling_bricks = 1000000;
};

void run_bench(const BenchOptions& o);

/// CG preconditioned by Trilinos ML smoothed-aggregation AMG, for the symmetrized quasi-Newton
/// solves of large MSS meshes. Near-null space: the six rigid-body modes of the free DOFs and,
/// for nodes on a lattice, the M2 grid's three hourglass (assembled twist) fields, which have
/// zero spring energy (bench_amg.cpp; without them GMRES iterations grow like N).
/// free_positions: rest coordinates of each free DOF's node (#free x 3, DOFs interleaved x,y,z).
/// factor_symmetric_part(A) of an A with at least lean_nonzeros nonzeros keeps no copy: ML
/// reads (A + A^T)/2 from A's rows (each entry's transpose found by binary search; products
/// scatter A^T x into one buffer per thread), with A's current values. Below it, a stored
/// copy (2^24 nonzeros: 200 MB).
constexpr long long kMlLeanNonzeros = 1LL << 24;
std::shared_ptr<mss::ExternalLinearSolver> make_ml_amg_cg(
    const Eigen::MatrixX3d& free_positions, double rtol = 1e-8, int max_iterations = 2000,
    long long lean_nonzeros = kMlLeanNonzeros);
/// The same ML hierarchy applied as one V-cycle per solve() (a fixed preconditioner for the
/// GMRES of the symmetrized Newton iteration; last_iterations() counts V-cycles).
std::shared_ptr<mss::ExternalLinearSolver> make_ml_amg_vcycle(
    const Eigen::MatrixX3d& free_positions, long long lean_nonzeros = kMlLeanNonzeros);

}  // namespace mssfem::experiments
