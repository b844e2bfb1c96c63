#pragma once
// Input side of the deal.II reference (internal to mssfem_fem_reference): validation of a
// mesh::Problem and its conversion to a coarse deal.II triangulation with boundary ids.
#include <deal.II/base/types.h>
#include <deal.II/distributed/tria.h>

#include <Eigen/Core>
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

}  // namespace mssfem::fem_reference::detail
