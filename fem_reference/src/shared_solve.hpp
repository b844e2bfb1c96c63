#pragma once
// Internal to fem_reference: what the static reference (elasticity.cpp) and the finite-strain
// one (finite_strain.cpp) share after assembly: the linear solvers (each Newton step of the
// latter is one such solve), on a Trilinos matrix distributed like the DoFHandler's owned DOFs
// (MPI_COMM_SELF or MPI_COMM_WORLD), and the displacement at sample points.
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/mapping.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>

#include <Eigen/Core>
#include <string>

#include "mssfem/fem_reference/fem_reference.hpp"

namespace mssfem::fem_reference::detail {

struct LinearSolveReport {
  std::string solver;  ///< "direct-umfpack", "direct-cholmod", "direct-amesos-klu" or "amg-cg"
  int iterations = 0;  ///< CG iterations (0 for direct)
};

/// Solves A x = b (x: owned, non-ghosted, any initial value) by the solver o.solver selects
/// (Auto: direct when dofs.n_dofs() <= o.direct_max_dofs): on one rank UMFPACK, or CHOLMOD's
/// supernodal Cholesky when `spd` (UMFPACK if A turns out not positive definite); Amesos KLU
/// when distributed; or CG + ML AMG whose near-null space is the six rigid-body modes about
/// `centre` at the DOFs' support points. Throws SolverError when a direct solver fails or CG
/// does not reach o.cg_rtol |b| within o.max_iterations. b must be non-zero.
LinearSolveReport solve_linear_system(const dealii::TrilinosWrappers::SparseMatrix& A,
                                      const dealii::TrilinosWrappers::MPI::Vector& b,
                                      dealii::TrilinosWrappers::MPI::Vector& x,
                                      const dealii::DoFHandler<3>& dofs,
                                      const dealii::Mapping<3>& mapping,
                                      const Eigen::Vector3d& centre, const FemOptions& o,
                                      bool spd = false);

/// The displacement field u (ghosted: owned + relevant DOFs of `dofs`) at each sample point,
/// #P by 3, on every rank. On one rank, when the points are exactly the nodes of p.mesh (which
/// stay vertices through refinement) and no vertex transform moved them, the vertex DOFs are
/// read; otherwise one RemotePointEvaluation. InputError naming a point outside the mesh.
Eigen::MatrixX3d sample_displacements(const mesh::Problem& p, bool vertices_moved,
                                      const dealii::DoFHandler<3>& dofs,
                                      const dealii::Mapping<3>& mapping,
                                      const dealii::TrilinosWrappers::MPI::Vector& u,
                                      const Eigen::MatrixX3d& pts);

}  // namespace mssfem::fem_reference::detail
