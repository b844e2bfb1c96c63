#pragma once
// Internal to mss: when the static and implicit dynamic solvers take the lattice multigrid.
#include <memory>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss::detail {

/// The lattice multigrid of the free DOFs (`fixed`: the eliminated ones, sorted) for
/// LinearSolver::multigrid (InputError if the nodes are not on a lattice), and for `automatic`
/// on an unsymmetric 3D tangent with at least min_free_dofs free DOFs (0: never) on a lattice;
/// else null.
std::shared_ptr<ExternalLinearSolver> choose_lattice_multigrid(const ForceModel& model,
                                                               const std::vector<int>& fixed,
                                                               LinearSolver linear,
                                                               int min_free_dofs,
                                                               const MultigridOptions& opt);

}  // namespace mssfem::mss::detail
