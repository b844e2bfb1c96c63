#pragma once
// Internal to mssfem_distributed (mss_distributed.cpp): the study's bricks as the coarse cells of
// a p4est triangulation on MPI_COMM_WORLD, their Q1 vector DoFs, the per-brick model of the
// bricks each rank owns, and the Dirichlet DoFs and external loads on those DoFs.
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/trilinos_vector.h>

#include <array>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include "mssfem/distributed/mss_distributed.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::distributed::detail {

using namespace dealii;
constexpr int dim = 3;
using Vector = TrilinosWrappers::MPI::Vector;
using Dof = types::global_dof_index;

/// Prefix of every error message of this library.
inline std::string where() {
  return "distributed MSS: ";
}

/// The bricks as deal.II cells, their DoFs, and the per-brick model of the owned ones.
struct Discretisation {
  MPI_Comm comm = MPI_COMM_WORLD;
  parallel::distributed::Triangulation<dim> tria{MPI_COMM_WORLD};
  FESystem<dim> fe{FE_Q<dim>(1), dim};
  DoFHandler<dim> dofs;
  IndexSet owned, relevant;
  /// Owned bricks (local index l): their global index and DoFs in kernel order 3a + c.
  std::vector<int> brick;
  std::vector<std::array<Dof, 24>> brick_dofs;
  mss::BrickModel model;  ///< local brick l = model brick l
  /// The DoFs of every node of an owned brick (nodes of ghost bricks are not needed).
  std::unordered_map<int, std::array<Dof, 3>> dof_of_node;
  /// Per kernel slot 3a + c: the cell-local DoF index of deal.II's FESystem.
  std::array<unsigned, 24> local_of_slot{};

  Discretisation(const mesh::Problem& p, const BrickModelFactory& make_bricks) : dofs(tria) {
    mesh::validate(p);
    const auto& m = p.mesh;
    std::vector<Point<dim>> vertices(static_cast<size_t>(m.num_nodes()));
    for (int n = 0; n < m.num_nodes(); ++n)
      vertices[static_cast<size_t>(n)] = Point<dim>(m.nodes(n, 0), m.nodes(n, 1), m.nodes(n, 2));
    std::vector<CellData<dim>> cells(static_cast<size_t>(m.num_bricks()));
    for (int b = 0; b < m.num_bricks(); ++b)
      for (unsigned a = 0; a < 8; ++a)  // a = sx + 2 sy + 4 sz is deal.II's lexicographic order
        cells[static_cast<size_t>(b)].vertices[a] = static_cast<unsigned>(m.bricks(b, a));
    try {
      tria.create_triangulation(vertices, cells, SubCellData());
    } catch (const std::exception& e) {
      throw InputError(where() + "deal.II rejected the brick mesh: " + e.what());
    }
    dofs.distribute_dofs(fe);
    owned = dofs.locally_owned_dofs();
    DoFTools::extract_locally_relevant_dofs(dofs, relevant);
    for (unsigned i = 0; i < fe.n_dofs_per_cell(); ++i) {
      const auto [component, vertex] = fe.system_to_component_index(i);
      local_of_slot[3 * vertex + component] = i;
    }

    mesh::HexMesh mine;  // every node, the owned bricks
    mine.nodes = m.nodes;
    std::vector<Dof> local(fe.n_dofs_per_cell());
    for (const auto& cell : dofs.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      const int b = cell->index();  // coarse cells keep the order they were given in
      for (unsigned a = 0; a < 8; ++a)
        if (cell->vertex_index(a) != static_cast<unsigned>(m.bricks(b, static_cast<int>(a))))
          throw SolverError(where() + "internal: cell " + std::to_string(b) +
                            " does not have the vertices of brick " + std::to_string(b));
      cell->get_dof_indices(local);
      std::array<Dof, 24> d{};
      for (unsigned s = 0; s < 24; ++s) d[s] = local[local_of_slot[s]];
      for (int a = 0; a < 8; ++a)
        dof_of_node[m.bricks(b, a)] = {d[3 * static_cast<unsigned>(a)],
                                       d[3 * static_cast<unsigned>(a) + 1],
                                       d[3 * static_cast<unsigned>(a) + 2]};
      brick.push_back(b);
      brick_dofs.push_back(d);
    }
    const auto nb = static_cast<Eigen::Index>(brick.size());
    mine.bricks.resize(nb, 8);
    if (m.sizes.rows() == m.num_bricks()) mine.sizes.resize(nb, 3);
    if (m.ijk.rows() == m.num_bricks()) mine.ijk.resize(nb, 3);
    for (Eigen::Index l = 0; l < nb; ++l) {
      const int b = brick[static_cast<size_t>(l)];
      mine.bricks.row(l) = m.bricks.row(b);
      if (mine.sizes.rows()) mine.sizes.row(l) = m.sizes.row(b);
      if (mine.ijk.rows()) mine.ijk.row(l) = m.ijk.row(b);
    }
    // The factory validates; an error on any rank stops all ranks with the same message.
    std::string error;
    try {
      model = make_bricks(mine);
    } catch (const std::exception& e) {
      error = e.what();
    }
    agree_on_error(error, "InputError");
  }

  /// Collective: when any rank has an error, every rank throws the first such message.
  void agree_on_error(const std::string& error, const char* kind) const {
    const std::vector<std::string> all = Utilities::MPI::all_gather(comm, error);
    for (const auto& e : all)
      if (!e.empty()) {
        if (std::string(kind) == "InputError") throw InputError(e);
        throw SolverError(e);
      }
  }

  /// Corner positions of local brick l: rest nodes plus the ghosted displacement u.
  mss::ElementPositions positions(const mesh::HexMesh& m, size_t l, const Vector& u) const {
    mss::ElementPositions xe;
    for (int a = 0; a < 8; ++a) {
      const int n = m.bricks(brick[l], a);
      for (int c = 0; c < 3; ++c)
        xe(c, a) = m.nodes(n, c) + u[brick_dofs[l][static_cast<size_t>(3 * a + c)]];
    }
    return xe;
  }

  /// Nodal vector (#N by 3, every rank) of a distributed one: owners fill, then a sum.
  Eigen::MatrixX3d gather(const mesh::HexMesh& m, const Vector& v) const {
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> out =
        Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(m.num_nodes(), 3);
    for (const auto& [n, d] : dof_of_node)
      if (owned.is_element(d[0]))
        for (int c = 0; c < 3; ++c) out(n, c) = v[d[static_cast<size_t>(c)]];
    MPI_Allreduce(MPI_IN_PLACE, out.data(), static_cast<int>(out.size()), MPI_DOUBLE, MPI_SUM,
                  comm);
    return out;
  }
};

/// The Dirichlet DOFs this rank sees (nodes of owned bricks) with their values.
inline std::vector<std::pair<Dof, double>> dirichlet(const mesh::Problem& p,
                                                     const Discretisation& d) {
  std::vector<std::pair<Dof, double>> out;
  for (const auto& [flat, value] : mesh::dirichlet_dofs(p)) {
    const auto it = d.dof_of_node.find(flat / 3);
    if (it != d.dof_of_node.end())
      out.emplace_back(it->second[static_cast<size_t>(flat % 3)], value);
  }
  return out;
}

/// The external loads as an owned vector (zero at Dirichlet DOFs).
inline Vector external_loads(const mesh::Problem& p, const Discretisation& d,
                             const AffineConstraints<double>& fixed) {
  const Eigen::MatrixX3d f = mesh::consistent_nodal_loads(p);
  Vector out(d.owned, d.comm);
  for (const auto& [n, dof] : d.dof_of_node)
    for (int c = 0; c < 3; ++c) {
      const Dof g = dof[static_cast<size_t>(c)];
      if (d.owned.is_element(g) && !fixed.is_constrained(g)) out[g] = f(n, c);
    }
  out.compress(VectorOperation::insert);
  return out;
}

}  // namespace mssfem::distributed::detail
