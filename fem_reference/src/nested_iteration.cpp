// Nested iteration's transfer between levels (nested_iteration.hpp). A cell on level r of coarse
// cell c is named by its child indices k_1 .. k_r; child k of a hexahedron occupies the octant
// (k & 1, k >> 1 & 1, k >> 2 & 1) / 2 + [0, 1/2]^3 of its parent's reference cell.
#include "nested_iteration.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/vector.h>

#include <algorithm>
#include <vector>

namespace mssfem::fem_reference::detail {

using namespace dealii;
namespace {
constexpr int dim = 3;

bool one_rank(const DoFHandler<dim>& dofs) {
  return Utilities::MPI::n_mpi_processes(dofs.get_triangulation().get_communicator()) == 1;
}

// Index of the level-`depth` ancestor of `cell` among coarse_cells 8^depth cells (the coarse
// cell id is the coarse cell's index for serial and p4est triangulations; both levels are built
// by the same build_triangulation).
size_t slot(const DoFHandler<dim>::active_cell_iterator& cell, const int depth) {
  const CellId id = cell->id();
  size_t k = id.get_coarse_cell_id();
  const auto children = id.get_child_indices();
  for (int l = 0; l < depth; ++l) k = 8 * k + children[static_cast<size_t>(l)];
  return k;
}
}  // namespace

std::shared_ptr<CellwiseField> cellwise_field(const DoFHandler<dim>& dofs,
                                              const TrilinosWrappers::MPI::Vector& u,
                                              const int degree, const int refinements) {
  if (!one_rank(dofs) || refinements < 0 || refinements > 8) return nullptr;
  const auto& tria = dofs.get_triangulation();
  auto f = std::make_shared<CellwiseField>();
  f->degree = degree;
  f->refinements = refinements;
  f->coarse_cells = static_cast<int>(tria.n_cells(0));
  f->dofs_per_cell = static_cast<int>(dofs.get_fe().n_dofs_per_cell());
  const size_t ndpc = static_cast<size_t>(f->dofs_per_cell);
  f->values.assign((static_cast<size_t>(f->coarse_cells) << (3 * refinements)) * ndpc, 0.0);
  Vector<double> cell_u(ndpc);
  for (const auto& cell : dofs.active_cell_iterators()) {
    if (cell->level() != refinements ||
        cell->id().get_coarse_cell_id() >= static_cast<unsigned>(f->coarse_cells))
      return nullptr;
    cell->get_dof_values(u, cell_u);
    std::copy(cell_u.begin(), cell_u.end(), f->values.begin() + slot(cell, refinements) * ndpc);
  }
  return f;
}

bool interpolate_cellwise(const CellwiseField& from, const DoFHandler<dim>& dofs,
                          TrilinosWrappers::MPI::Vector& u) {
  const auto& tria = dofs.get_triangulation();
  if (!one_rank(dofs) || from.degree < 1 || from.refinements < 0 ||
      from.coarse_cells != static_cast<int>(tria.n_cells(0)))
    return false;
  const FE_Q<dim> base(static_cast<unsigned>(from.degree));
  const FESystem<dim> fe_from(base, dim);
  const size_t nf = fe_from.n_dofs_per_cell();
  if (static_cast<int>(nf) != from.dofs_per_cell ||
      from.values.size() != (static_cast<size_t>(from.coarse_cells) << (3 * from.refinements)) * nf)
    return false;
  for (const auto& cell : dofs.active_cell_iterators())
    if (cell->level() < from.refinements ||
        cell->id().get_coarse_cell_id() >= static_cast<unsigned>(from.coarse_cells))
      return false;
  const auto& fe = dofs.get_fe();
  const unsigned n = fe.n_dofs_per_cell();
  const std::vector<Point<dim>>& support = fe.get_unit_support_points();
  // from's DOFs by component: (cell DOF, scalar shape index)
  std::vector<std::vector<std::pair<unsigned, unsigned>>> by_comp(dim);
  for (unsigned j = 0; j < nf; ++j) {
    const auto ci = fe_from.system_to_component_index(j);
    by_comp[ci.first].emplace_back(j, ci.second);
  }
  std::vector<char> done(dofs.n_dofs(), 0);
  std::vector<types::global_dof_index> indices(n);
  for (const auto& cell : dofs.active_cell_iterators()) {
    // The cell's reference cell inside its level-from.refinements ancestor's: lo + h [0, 1]^3.
    const CellId id = cell->id();  // the view below points into it
    const auto children = id.get_child_indices();
    Point<dim> lo;
    double h = 1;
    for (int l = from.refinements; l < cell->level(); ++l) {
      const unsigned k = children[static_cast<size_t>(l)];
      h /= 2;
      for (unsigned d = 0; d < dim; ++d) lo[d] += h * ((k >> d) & 1U);
    }
    const double* values = from.values.data() + slot(cell, from.refinements) * nf;
    cell->get_dof_indices(indices);
    for (unsigned i = 0; i < n; ++i) {
      if (done[indices[i]]) continue;
      done[indices[i]] = 1;
      const Point<dim> xi = lo + h * support[i];
      double v = 0;
      for (const auto& [j, s] : by_comp[fe.system_to_component_index(i).first])
        v += values[j] * base.shape_value(s, xi);
      u[indices[i]] = v;
    }
  }
  u.compress(VectorOperation::insert);
  return true;
}

}  // namespace mssfem::fem_reference::detail
