// Small-strain isotropic linear elasticity with deal.II: DOFs, constraints, assembly, solvers,
// point evaluation and VTK output (problem_input.cpp checks the input and builds the coarse mesh).
#include <deal.II/base/function.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_renumbering.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>
#include <deal.II/lac/vector_memory.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/vector_tools.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "postprocessing.hpp"
#include "problem_input.hpp"
#include "assembly_kernels.hpp"
#include "dead_loads.hpp"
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
using detail::FieldFunction;
using detail::StressPostprocessor;
using detail::where;
using detail::ensure_mpi;
constexpr int dim = 3;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}


// ---------------------------------------------------------------------------------------------
// One solve, in the phases of deal.II step-8 / step-40 (ElasticProblem / LaplaceProblem):
// make_grid, setup_system, assemble_system, solve, evaluate (sample points), output_results.

class ElasticityProblem {
 public:
  ElasticityProblem(const mesh::Problem& p, const FemOptions& o);
  FemSolution run(const Eigen::MatrixX3d& pts, const std::string& vtu_path);

 private:
  void make_grid();     // coarse mesh, refinement, vertex_transform
  void setup_system();  // DOFs (support-point-wise), hanging-node and Dirichlet constraints
  std::map<types::global_dof_index, double> prescribed_values() const;
  void assemble_system();  // K and f: body force, tractions, point loads
  void solve();  // dispatch, then residual check; sets `u`
  void evaluate(const Eigen::MatrixX3d& pts);  // u_at_points, max_abs_u, l2_error
  void output_results(const std::string& vtu_path) const;

  // Inputs and the communicator (MPI_COMM_SELF unless o.distributed).
  const Clock::time_point t_start;
  const mesh::Problem& p;
  const FemOptions& o;
  const MPI_Comm comm;
  const unsigned n_ranks;
  const bool root, talk;    // talk: progress on stderr (o.verbose, rank 0 of MPI_COMM_WORLD)
  const double lambda, mu;  // Lame parameters from E, nu
  // Discretisation: Q_p^3 on the (refined, transformed) brick mesh with a Q1 mapping.
  parallel::distributed::Triangulation<dim> tria;
  detail::BoundaryIds ids;
  const MappingQ<dim> mapping;
  const FESystem<dim> fe;
  DoFHandler<dim> dof_handler;
  IndexSet owned, relevant;
  AffineConstraints<double> constraints;  // hanging nodes + inhomogeneous Dirichlet values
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
      n_ranks(Utilities::MPI::n_mpi_processes(comm)),
      root(Utilities::MPI::this_mpi_process(comm) == 0),
      talk(o.verbose && root && Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0),
      lambda(p.material.lambda()),
      mu(p.material.mu()),
      tria(comm),
      mapping(1),
      fe(FE_Q<dim>(static_cast<unsigned>(o.degree)), dim),
      dof_handler(tria) {
  sol.degree = o.degree;
  sol.refinements = o.refinements;
  sol.mpi_ranks = static_cast<int>(n_ranks);
}

FemSolution ElasticityProblem::run(const Eigen::MatrixX3d& pts, const std::string& vtu_path) {
  make_grid();
  setup_system();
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
    const auto t_out = Clock::now();
    output_results(vtu_path);
    sol.output_s = seconds_since(t_out);
  }
  sol.total_s = seconds_since(t_start);
  return sol;
}

void ElasticityProblem::make_grid() {
  ids = detail::build_triangulation(p, tria);
  if (o.refinements > 0) tria.refine_global(static_cast<unsigned>(o.refinements));
  if (o.vertex_transform) {
    GridTools::transform(
        [&](const Point<dim>& x) {
          const Eigen::Vector3d y = o.vertex_transform(Eigen::Vector3d(x[0], x[1], x[2]));
          return Point<dim>(y[0], y[1], y[2]);
        },
        tria);
  }
  sol.cells = static_cast<long long>(tria.n_global_active_cells());
}

void ElasticityProblem::setup_system() {
  dof_handler.distribute_dofs(fe);
  // x, y, z of each support point consecutive: what ML's "PDE equations" = 3 expects.
  DoFRenumbering::support_point_wise(dof_handler);
  sol.dofs = static_cast<long long>(dof_handler.n_dofs());
  owned = dof_handler.locally_owned_dofs();
  DoFTools::extract_locally_relevant_dofs(dof_handler, relevant);
  if (talk)
    std::cerr << where() << "Q" << o.degree << " r=" << o.refinements << ": " << sol.cells
              << " cells, " << sol.dofs << " DOFs on " << n_ranks << " rank(s)\n";

  const std::map<types::global_dof_index, double> prescribed = prescribed_values();
  constraints.reinit(relevant);
  DoFTools::make_hanging_node_constraints(dof_handler, constraints);
  for (const auto& [dof, v] : prescribed) {
    if (!relevant.is_element(dof)) continue;
    constraints.add_line(dof);
    constraints.set_inhomogeneity(dof, v);
  }
  constraints.close();
  const double n_prescribed = Utilities::MPI::sum(
      static_cast<double>(std::count_if(prescribed.begin(), prescribed.end(),
                                        [&](const auto& e) { return owned.is_element(e.first); })),
      comm);
  if (n_prescribed < 1)
    throw InputError(where() + "the Dirichlet conditions constrain no degree of freedom");
}

std::map<types::global_dof_index, double> ElasticityProblem::prescribed_values() const {
  return detail::prescribed_values(p, ids, mapping, dof_handler);
}

// Stiffness K and load f, cell by cell as in step-8's assemble_system (with the scalar-gradient
// products G below), copied to the global system by distribute_local_to_global.
void ElasticityProblem::assemble_system() {
  TrilinosWrappers::SparsityPattern sp(owned, owned, relevant, comm);
  DoFTools::make_sparsity_pattern(dof_handler, sp, constraints, false,
                                  Utilities::MPI::this_mpi_process(comm));
  sp.compress();
  matrix.reinit(sp);
  rhs.reinit(owned, comm);

  const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
  const QGauss<dim - 1> face_quad(static_cast<unsigned>(o.degree + 1));
  FEValues<dim> fev(
      mapping, fe, quad,
      update_values | update_gradients | update_JxW_values | update_quadrature_points);
  FEFaceValues<dim> fefv(mapping, fe, face_quad,
                         update_values | update_JxW_values | update_quadrature_points);
  const unsigned ndpc = fe.n_dofs_per_cell();
  FullMatrix<double> cell_matrix(ndpc, ndpc);
  Vector<double> cell_rhs(ndpc);
  std::vector<types::global_dof_index> local_dofs(ndpc);
  detail::IsotropicStiffness kernel(fe);
  const detail::DeadLoads loads(p, o, ids);

  for (const auto& cell : dof_handler.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fev.reinit(cell);
    kernel.cell_matrix(fev, lambda, mu, cell_matrix);
    cell_rhs = 0;
    loads.add_cell_loads(cell, fev, fefv, cell_rhs);
    cell->get_dof_indices(local_dofs);
    constraints.distribute_local_to_global(cell_matrix, cell_rhs, local_dofs, matrix, rhs);
  }
  loads.add_point_loads(dof_handler, constraints, rhs);
  matrix.compress(VectorOperation::add);
  rhs.compress(VectorOperation::add);
}

// Direct (UMFPACK on one rank, Amesos KLU when distributed) or AMG-CG (FemOptions::Solver),
// then the constrained values and the residual check common to every solver.
void ElasticityProblem::solve() {
  TrilinosWrappers::MPI::Vector x(owned, comm);
  const double rhs_norm = rhs.l2_norm();
  if (rhs_norm == 0) {
    sol.solver = "none (zero load)";
  } else {
    const detail::LinearSolveReport r = detail::solve_linear_system(
        matrix, rhs, x, dof_handler, mapping, p.mesh.nodes.colwise().mean().transpose(), o);
    sol.solver = r.solver;
    sol.iterations = r.iterations;
  }
  constraints.distribute(x);
  {
    // Residual of the constrained system as a check on every solver.
    // (constrained rows hold diag * (x_i - g_i) and are zeroed below).
    TrilinosWrappers::MPI::Vector r(owned, comm);
    matrix.vmult(r, x);
    r -= rhs;
    for (const auto dof : owned)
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
  u.reinit(owned, relevant, comm);
  u = x;
}

// Point values (every rank asks for all points, so every rank gets all values) and the L2 error.
void ElasticityProblem::evaluate(const Eigen::MatrixX3d& pts) {
  sol.u_at_points = detail::sample_displacements(p, static_cast<bool>(o.vertex_transform),
                                                 dof_handler, mapping, u, pts);
  if (pts.rows() > 0) sol.max_abs_u = sol.u_at_points.rowwise().norm().maxCoeff();
  if (o.exact_solution) {
    Vector<float> cellwise(tria.n_active_cells());
    const FieldFunction exact(o.exact_solution);
    VectorTools::integrate_difference(mapping, dof_handler, u, exact, cellwise,
                                      QGauss<dim>(static_cast<unsigned>(o.degree + 2)),
                                      VectorTools::L2_norm);
    sol.l2_error = VectorTools::compute_global_error(tria, cellwise, VectorTools::L2_norm);
  }
}

// Displacement, stress and von Mises (StressPostprocessor) and the subdomain, as in step-40's
// output_results; written to vtu_path.tmp, then renamed so readers never see a partial file.
void ElasticityProblem::output_results(const std::string& vtu_path) const {
  StressPostprocessor stress(lambda, mu);
  DataOut<dim> out;
  out.attach_dof_handler(dof_handler);
  std::vector<DataComponentInterpretation::DataComponentInterpretation> interp(
      dim, DataComponentInterpretation::component_is_part_of_vector);
  out.add_data_vector(u, std::vector<std::string>(dim, "displacement"), DataOut<dim>::type_dof_data,
                      interp);
  out.add_data_vector(u, stress);
  Vector<float> subdomain(tria.n_active_cells());
  subdomain = static_cast<float>(tria.locally_owned_subdomain());
  out.add_data_vector(subdomain, "subdomain");
  out.build_patches(mapping, static_cast<unsigned>(o.degree));
  const std::string tmp = vtu_path + ".tmp";
  out.write_vtu_in_parallel(tmp, comm);
  MPI_Barrier(comm);
  if (root && std::rename(tmp.c_str(), vtu_path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(where() + "cannot write '" + vtu_path + "'");
  }
  MPI_Barrier(comm);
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
