#pragma once
// Algebraic multigrid for the large MSS static solves: Trilinos ML smoothed aggregation behind
// mss::ExternalLinearSolver (plugged in through mss::StaticOptions::external). A deal.II/Trilinos
// target of its own so that mss/ stays free of both.
#include <Eigen/Core>
#include <memory>

#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::solvers {

/// CG preconditioned by Trilinos ML smoothed-aggregation AMG, for the symmetrized quasi-Newton
/// solves of large MSS meshes. Near-null space: the six rigid-body modes of the free DOFs and,
/// for nodes on a lattice, the M2 grid's three hourglass (assembled twist) fields, which have
/// zero spring energy (ml_amg.cpp; without them GMRES iterations grow like N).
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

}  // namespace mssfem::solvers
