#pragma once
// Geometric multigrid on a brick lattice: one V-cycle as the preconditioner of the static and
// implicit solvers' GMRES (an ExternalLinearSolver, so solve_static needs no other library).
//
// Levels: the rest nodes must lie on a rectilinear lattice (each node at the crossing of three
// axis coordinates, spacing free per axis). Each coarser level keeps every other lattice plane
// of each axis with more than two planes, and the last one (so any count coarsens). Its
// prolongation P interpolates each displacement component trilinearly in the rest coordinates
// (exact for the rigid modes, which are linear); its operator is the Galerkin P^T A P, formed
// on all OpenMP threads. The coarsest level is factored by CHOLMOD (UMFPACK for an unsymmetric
// matrix).
//
// The hourglass branch: the 12-edge + 4-diagonal grid has three zero-spring-energy fields,
// u_x = (-1)^(j+k), u_y = (-1)^(i+k), u_z = (-1)^(i+j) (model.md section 5; (i, j, k) the node's
// lattice index), and their smooth envelopes are the clamped tangent's lowest modes, which no
// trilinear interpolant represents. The finest level therefore has a second coarse space, the
// envelope phi of u_c = s_c phi_c with P_h = S P (S the diagonal of the signs s_c), corrected
// after the trilinear one (multiplicative); below it both branches coarsen trilinearly.
// (One space [P, S P] would be rank deficient: the coarse checkerboard of P equals minus a
// field of S P.)
//
// Smoother: Chebyshev of the Jacobi-preconditioned operator on [lambda_max / range, lambda_max],
// lambda_max from Lanczos steps (times 1.1), pre and post. Dirichlet DOFs are eliminated:
// the levels see the free DOFs only, a coarse DOF is free where the fine DOF at its node is.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss {

/// A V-cycle (MultigridOptions in static_solver.hpp) of the symmetric matrix passed to factor(),
/// or of the unsymmetric one passed to factor_unsymmetric (with MultigridOptions::unsymmetric)
/// (K[free, free] of a mesh whose #N by 3 rest nodes, metres, are `rest_nodes`; `fixed_dofs` are
/// the eliminated DOFs 3 n + c, sorted). Throws InputError if the nodes are not on a rectilinear
/// lattice (two nodes at one lattice point, or a lattice box of more than 8 points per node) or an
/// option is out of range.
std::shared_ptr<ExternalLinearSolver> make_lattice_multigrid(const Eigen::MatrixX3d& rest_nodes,
                                                             const std::vector<int>& fixed_dofs,
                                                             const MultigridOptions& opt = {});

}  // namespace mssfem::mss
