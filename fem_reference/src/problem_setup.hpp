#pragma once
// Internal to fem_reference: what every deal.II problem of this library starts from
// (problem_setup.cpp). Validation of a mesh::Problem, its bricks as a coarse triangulation with
// the boundary ids of the used sets, and the skeleton of one Q_p problem on it: the refined
// grid, FESystem(FE_Q(p), 3) and its DoFs, the Dirichlet values and constraints, the
// displacement at sample points and the .vtu output. Each problem adds its own assembly and solve.
#include <deal.II/base/index_set.h>
#include <deal.II/base/types.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>

#include "mssfem/fem_reference/fem_reference.hpp"

namespace mssfem::fem_reference::detail {

/// Prefix of every error message of this library.
inline std::string where() {
  return "fem_reference: ";
}

/// Throws InputError naming the offending item (option, material, set, load, free rigid-body
/// mode, non-finite sample point); then mesh::validate(p).
void check_input(const mesh::Problem& p, const FemOptions& o, const Eigen::MatrixX3d& points);

struct BoundaryIds {
  /// Face sets used by a Dirichlet condition or a traction, numbered from 1 (0: other faces).
  std::map<std::string, dealii::types::boundary_id> id_of_set;
};

/// Creates the coarse triangulation (one cell per brick, same vertices) with boundary ids of
/// the used face sets.
BoundaryIds build_triangulation(const mesh::Problem& p,
                                dealii::parallel::distributed::Triangulation<3>& tria);

/// One Q_p problem on the brick mesh (the phases make_grid and setup_system of deal.II's
/// step-8 / step-40, up to the constraints), built by the constructor.
class ProblemSetup {
 public:
  using Dof = dealii::types::global_dof_index;
  using Vec = dealii::TrilinosWrappers::MPI::Vector;

  /// Q_p, p = o.degree, on the bricks refined o.refinements times and moved by
  /// o.vertex_transform, partitioned over comm (MPI_COMM_SELF: one rank). support_point_wise:
  /// the DoFs renumbered so that x, y, z of each support point are consecutive (what ML's "PDE
  /// equations" = 3 expects). InputError when the Dirichlet conditions constrain no DoF.
  ProblemSetup(const mesh::Problem& p, const FemOptions& o, MPI_Comm comm, bool support_point_wise);

  /// Hanging-node constraints and a line for each relevant prescribed DoF, with inhomogeneity
  /// value(dof, g) (g its Dirichlet value); homogeneous lines when value is empty.
  dealii::AffineConstraints<double> constraints(
      const std::function<double(Dof, double)>& value = {}) const;

  /// sol.u_at_points = u (ghosted) at pts (#P x 3, on every rank) and sol.max_abs_u.
  void sample(const Vec& u, const Eigen::MatrixX3d& pts, FemSolution& sol) const;

  /// The displacement u (ghosted), the quantities of `field` and, when `subdomain`, each
  /// cell's rank, written to vtu_path.tmp and then renamed (readers never see a partial file).
  void write_vtu(const Vec& u, const dealii::DataPostprocessor<3>& field, bool subdomain,
                 const std::string& vtu_path) const;

  long long cells() const { return static_cast<long long>(tria.n_global_active_cells()); }
  long long dofs() const { return static_cast<long long>(dof_handler.n_dofs()); }

  const mesh::Problem& p;
  const FemOptions& o;
  const MPI_Comm comm;
  dealii::parallel::distributed::Triangulation<3> tria;
  BoundaryIds ids;
  const dealii::MappingQ<3> mapping;
  const dealii::FESystem<3> fe;
  dealii::DoFHandler<3> dof_handler;
  dealii::IndexSet owned, relevant;
  std::map<Dof, double> prescribed;  ///< the Dirichlet value g of each prescribed DoF (full load)

 private:
  void make_grid();
  void setup_dofs(bool support_point_wise);
};

}  // namespace mssfem::fem_reference::detail
