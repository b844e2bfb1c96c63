// Small-strain isotropic linear elasticity with deal.II: assembly, solve, L2 error and the stress
// output, on the grid, DoFs and constraints of problem_setup.hpp.
#include <deal.II/base/function.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>
#include <deal.II/lac/vector_memory.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "assembly_kernels.hpp"
#include "dead_loads.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "postprocessing.hpp"
#include "problem_setup.hpp"
#include "shared_solve.hpp"

namespace mssfem::fem_reference {

namespace detail {
void ensure_mpi() {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) return;
  // ~MPI_InitFinalize releases deal.II's vector pools (function-local statics). A pool first
  // used after this static session would be destroyed before it at exit -> segfault; construct
  // the pools this library uses first so that they outlive the session.
  GrowingVectorMemory<TrilinosWrappers::MPI::Vector>::release_unused_memory();
  GrowingVectorMemory<Vector<double>>::release_unused_memory();
  GrowingVectorMemory<Vector<float>>::release_unused_memory();
  GrowingVectorMemory<LinearAlgebra::distributed::Vector<double>>::release_unused_memory();
  GrowingVectorMemory<LinearAlgebra::distributed::Vector<float>>::release_unused_memory();
  static int argc = 1;
  static char name[] = "mssfem_fem_reference";
  static char* args[] = {name, nullptr};
  static char** argv = args;
  static Utilities::MPI::MPI_InitFinalize session(argc, argv, 1);
}
}  // namespace detail

namespace {

using namespace dealii;
using detail::ensure_mpi;
using detail::FieldFunction;
using detail::StressPostprocessor;
using detail::where;
constexpr int dim = 3;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// ---------------------------------------------------------------------------------------------
// One solve, in the phases of deal.II step-8 / step-40 (ElasticProblem / LaplaceProblem):
// make_grid and setup_system (detail::ProblemSetup), assemble_system, solve, evaluate (sample
// points), output_results (ProblemSetup::write_vtu).

class ElasticityProblem {
 public:
  ElasticityProblem(const mesh::Problem& p, const FemOptions& o);
  FemSolution run(const Eigen::MatrixX3d& pts, const std::string& vtu_path);

 private:
  void assemble_system();                      // K and f: body force, tractions, point loads
  void solve();                                // dispatch, then residual check; sets `u`
  void evaluate(const Eigen::MatrixX3d& pts);  // u_at_points, max_abs_u, l2_error

  // Inputs and the communicator (MPI_COMM_SELF unless o.distributed).
  const Clock::time_point t_start;
  const mesh::Problem& p;
  const FemOptions& o;
  const MPI_Comm comm;
  const bool talk;          // progress on stderr (o.verbose, rank 0 of MPI_COMM_WORLD)
  const double lambda, mu;  // Lame parameters from E, nu
  // Q_p^3 on the (refined, transformed) brick mesh with a Q1 mapping, DoFs support-point-wise.
  const detail::ProblemSetup setup;
  const AffineConstraints<double> constraints;  // hanging nodes + inhomogeneous Dirichlet values
  // Linear system (owned rows) and the ghosted solution.
  TrilinosWrappers::SparseMatrix matrix;
  TrilinosWrappers::MPI::Vector rhs;
  TrilinosWrappers::MPI::Vector u;
  FemSolution sol;  // the result, filled phase by phase
};

ElasticityProblem::ElasticityProblem(const mesh::Problem& p_, const FemOptions& o_)
    : t_start(Clock::now()),
      p(p_),
      o(o_),
      comm(o.distributed ? MPI_COMM_WORLD : MPI_COMM_SELF),
      talk(o.verbose && Utilities::MPI::this_mpi_process(comm) == 0 &&
           Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0),
      lambda(p.material.lambda()),
      mu(p.material.mu()),
      setup(p, o, comm, /*support_point_wise=*/true),
      constraints(setup.constraints([](auto, const double g) { return g; })) {
  sol.degree = o.degree;
  sol.refinements = o.refinements;
  sol.mpi_ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(comm));
  sol.cells = setup.cells();
  sol.dofs = setup.dofs();
  if (talk)
    std::cerr << where() << "Q" << o.degree << " r=" << o.refinements << ": " << sol.cells
              << " cells, " << sol.dofs << " DOFs on " << sol.mpi_ranks << " rank(s)\n";
}

FemSolution ElasticityProblem::run(const Eigen::MatrixX3d& pts, const std::string& vtu_path) {
  const auto t_asm = Clock::now();
  sol.setup_s = seconds_since(t_start);
  assemble_system();
  sol.assemble_s = seconds_since(t_asm);
  const auto t_solve = Clock::now();
  solve();
  sol.solve_s = seconds_since(t_solve);
  if (talk)
    std::cerr << where() << sol.solver << ": " << sol.iterations << " iterations, residual "
              << sol.relative_residual << ", assembly " << sol.assemble_s << " s, solve "
              << sol.solve_s << " s\n";
  const auto t_eval = Clock::now();
  evaluate(pts);
  sol.evaluate_s = seconds_since(t_eval);
  if (!vtu_path.empty()) {
    // Displacement, stress and von Mises (StressPostprocessor) and the subdomain, as in step-40's
    // output_results.
    const auto t_out = Clock::now();
    setup.write_vtu(u, StressPostprocessor(lambda, mu), /*subdomain=*/true, vtu_path);
    sol.output_s = seconds_since(t_out);
  }
  sol.total_s = seconds_since(t_start);
  return sol;
}

// Stiffness K and load f, cell by cell as in step-8's assemble_system (with the scalar-gradient
// products G below), copied to the global system by distribute_local_to_global.
void ElasticityProblem::assemble_system() {
  TrilinosWrappers::SparsityPattern sp(setup.owned, setup.owned, setup.relevant, comm);
  DoFTools::make_sparsity_pattern(setup.dof_handler, sp, constraints, false,
                                  Utilities::MPI::this_mpi_process(comm));
  sp.compress();
  matrix.reinit(sp);
  rhs.reinit(setup.owned, comm);

  const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
  const QGauss<dim - 1> face_quad(static_cast<unsigned>(o.degree + 1));
  const FESystem<dim>& fe = setup.fe;
  FEValues<dim> fev(
      setup.mapping, fe, quad,
      update_values | update_gradients | update_JxW_values | update_quadrature_points);
  FEFaceValues<dim> fefv(setup.mapping, fe, face_quad,
                         update_values | update_JxW_values | update_quadrature_points);
  const unsigned ndpc = fe.n_dofs_per_cell();
  FullMatrix<double> cell_matrix(ndpc, ndpc);
  Vector<double> cell_rhs(ndpc);
  std::vector<types::global_dof_index> local_dofs(ndpc);
  detail::IsotropicStiffness kernel(fe);
  const detail::DeadLoads loads(p, o, setup.ids);

  for (const auto& cell : setup.dof_handler.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fev.reinit(cell);
    kernel.cell_matrix(fev, lambda, mu, cell_matrix);
    cell_rhs = 0;
    loads.add_cell_loads(cell, fev, fefv, cell_rhs);
    cell->get_dof_indices(local_dofs);
    constraints.distribute_local_to_global(cell_matrix, cell_rhs, local_dofs, matrix, rhs);
  }
  loads.add_point_loads(setup.dof_handler, constraints, rhs);
  matrix.compress(VectorOperation::add);
  rhs.compress(VectorOperation::add);
}

// Direct (UMFPACK on one rank, Amesos KLU when distributed) or AMG-CG (FemOptions::Solver),
// then the constrained values and the residual check common to every solver.
void ElasticityProblem::solve() {
  TrilinosWrappers::MPI::Vector x(setup.owned, comm);
  const double rhs_norm = rhs.l2_norm();
  if (rhs_norm == 0) {
    sol.solver = "none (zero load)";
  } else {
    const detail::LinearSolveReport r =
        detail::solve_linear_system(matrix, rhs, x, setup.dof_handler, setup.mapping,
                                    p.mesh.nodes.colwise().mean().transpose(), o);
    sol.solver = r.solver;
    sol.iterations = r.iterations;
  }
  constraints.distribute(x);
  {
    // Residual of the constrained system as a check on every solver.
    // (constrained rows hold diag * (x_i - g_i) and are zeroed below).
    TrilinosWrappers::MPI::Vector r(setup.owned, comm);
    matrix.vmult(r, x);
    r -= rhs;
    for (const auto dof : setup.owned)
      if (constraints.is_constrained(dof)) r[dof] = 0;
    r.compress(VectorOperation::insert);
    sol.relative_residual = rhs_norm > 0 ? r.l2_norm() / rhs_norm : 0;
  }
  if (!std::isfinite(x.l2_norm()))
    throw SolverError(where() + "the solution is not finite (" + sol.solver + ")");
  if (sol.solver.rfind("direct", 0) == 0 && sol.relative_residual > 1e-6)
    throw SolverError(where() + sol.solver + " returned relative residual " +
                      std::to_string(sol.relative_residual) +
                      ": the stiffness is (nearly) singular; are the rigid-body modes fixed?");
  u.reinit(setup.owned, setup.relevant, comm);
  u = x;
}

// Point values (every rank asks for all points, so every rank gets all values) and the L2 error.
void ElasticityProblem::evaluate(const Eigen::MatrixX3d& pts) {
  setup.sample(u, pts, sol);
  if (o.exact_solution) {
    Vector<float> cellwise(setup.tria.n_active_cells());
    const FieldFunction exact(o.exact_solution);
    VectorTools::integrate_difference(setup.mapping, setup.dof_handler, u, exact, cellwise,
                                      QGauss<dim>(static_cast<unsigned>(o.degree + 2)),
                                      VectorTools::L2_norm);
    sol.l2_error = VectorTools::compute_global_error(setup.tria, cellwise, VectorTools::L2_norm);
  }
}

}  // namespace

FemSolution solve_fem(const mesh::Problem& problem, const FemOptions& options,
                      const Eigen::MatrixX3d& sample_points, const std::string& vtu_path) {
  ensure_mpi();
  detail::check_input(problem, options, sample_points);
  return detail::translating_errors("deal.II/Trilinos failure", [&] {
    return ElasticityProblem(problem, options).run(sample_points, vtu_path);
  });
}

struct MpiSession::Impl {
  Impl(int& argc, char**& argv) : session(argc, argv, 1) {}
  Utilities::MPI::MPI_InitFinalize session;
};

MpiSession::MpiSession(int& argc, char**& argv) : impl_(std::make_unique<Impl>(argc, argv)) {}
MpiSession::~MpiSession() = default;

int mpi_rank() {
  ensure_mpi();
  return static_cast<int>(Utilities::MPI::this_mpi_process(MPI_COMM_WORLD));
}
int mpi_size() {
  ensure_mpi();
  return static_cast<int>(Utilities::MPI::n_mpi_processes(MPI_COMM_WORLD));
}

}  // namespace mssfem::fem_reference
