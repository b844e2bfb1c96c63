#pragma once
// Internal to fem_reference: nested iteration's transfer of a Q_p field between levels of the
// same coarse mesh (finite_strain.cpp). Serial only; cells are addressed by their child paths,
// so no point search is needed.
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/lac/trilinos_vector.h>

#include <memory>

#include "mssfem/fem_reference/fem_reference.hpp"

namespace mssfem::fem_reference::detail {

/// u (ghosted) cell by cell; nullptr unless every active cell is on level `refinements` of a
/// one-rank triangulation.
std::shared_ptr<CellwiseField> cellwise_field(const dealii::DoFHandler<3>& dofs,
                                              const dealii::TrilinosWrappers::MPI::Vector& u,
                                              int degree, int refinements);

/// u (owned, one rank) = the interpolant of `from` at the support points of `dofs`: each cell's
/// support points mapped into the reference cell of its ancestor on from's level, where from's
/// Q_p shape functions are evaluated. false (u untouched) unless `from` is on a level no finer
/// than every active cell of `dofs`, on the same number of coarse cells.
bool interpolate_cellwise(const CellwiseField& from, const dealii::DoFHandler<3>& dofs,
                          dealii::TrilinosWrappers::MPI::Vector& u);

}  // namespace mssfem::fem_reference::detail
