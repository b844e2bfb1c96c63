// What the static and finite-strain references share (shared_solve.hpp): UMFPACK, Amesos KLU,
// CG with ML AMG on the rigid-body modes (step-40's set-up), and point sampling.
#include "shared_solve.hpp"

#include <Epetra_CrsMatrix.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/mpi_remote_point_evaluation.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/component_mask.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_solver.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/vector_tools_evaluate.h>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
#include <Teuchos_ParameterList.hpp>
#include <algorithm>
#include <map>
#include <memory>
#include <sstream>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "problem_setup.hpp"

namespace mssfem::fem_reference::detail {

using namespace dealii;
namespace {
constexpr int dim = 3;

// f(row, column, value) for every stored entry of the rows this rank owns, through Epetra's
// row views (TrilinosWrappers::SparseMatrix's iterators copy each row and search the maps per
// entry: 30x slower, seconds for a few thousand DOFs).
template <class F>
void for_each_entry(const TrilinosWrappers::SparseMatrix& A, F&& f) {
  const Epetra_CrsMatrix& M = A.trilinos_matrix();
  for (int lr = 0; lr < M.NumMyRows(); ++lr) {
    int n = 0;
    double* values = nullptr;
    int* columns = nullptr;
    M.ExtractMyRowView(lr, n, values, columns);
    const auto row = static_cast<types::global_dof_index>(M.GRID64(lr));
    for (int k = 0; k < n; ++k)
      f(row, static_cast<types::global_dof_index>(M.GCID64(columns[k])), values[k]);
  }
}

// Serial direct solve: the Trilinos matrix copied into a deal.II SparseMatrix for UMFPACK.
void solve_umfpack(const TrilinosWrappers::SparseMatrix& A,
                   const TrilinosWrappers::MPI::Vector& rhs, TrilinosWrappers::MPI::Vector& x) {
  const auto n = A.m();
  DynamicSparsityPattern dsp(n);
  for_each_entry(A, [&](auto r, auto c, double) { dsp.add(r, c); });
  SparsityPattern spp;
  spp.copy_from(dsp);
  SparseMatrix<double> a(spp);
  for_each_entry(A, [&](auto r, auto c, double v) { a.set(r, c, v); });
  Vector<double> b(n);
  for (types::global_dof_index r = 0; r < n; ++r) b[r] = rhs[r];
  SparseDirectUMFPACK umf;
  try {
    umf.initialize(a);
    umf.solve(b);
  } catch (const std::exception& e) {
    throw SolverError(where() +
                      "UMFPACK failed (singular stiffness: are the rigid-body "
                      "modes constrained?): " +
                      e.what());
  }
  for (types::global_dof_index r = 0; r < n; ++r) x[r] = b[r];
  x.compress(VectorOperation::insert);
}

// Serial Cholesky (CHOLMOD supernodal, lower triangle of A); false if A is not positive definite.
bool solve_cholmod(const TrilinosWrappers::SparseMatrix& A,
                   const TrilinosWrappers::MPI::Vector& rhs, TrilinosWrappers::MPI::Vector& x) {
  const auto n = static_cast<Eigen::Index>(A.m());
  std::vector<Eigen::Triplet<double>> lower;
  lower.reserve(A.n_nonzero_elements() / 2 + A.m());
  for_each_entry(A, [&](auto r, auto c, double v) {
    if (c <= r) lower.emplace_back(static_cast<int>(r), static_cast<int>(c), v);
  });
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(lower.begin(), lower.end());
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt;
  llt.cholmod().print = 0;  // "not positive definite" is an answer here (UMFPACK follows)
  llt.compute(a);
  if (llt.info() != Eigen::Success) return false;
  Eigen::VectorXd b(n);
  for (Eigen::Index r = 0; r < n; ++r) b[r] = rhs[static_cast<types::global_dof_index>(r)];
  const Eigen::VectorXd y = llt.solve(b);
  if (llt.info() != Eigen::Success || !y.allFinite()) return false;
  for (Eigen::Index r = 0; r < n; ++r) x[static_cast<types::global_dof_index>(r)] = y[r];
  x.compress(VectorOperation::insert);
  return true;
}

void solve_amesos_klu(const TrilinosWrappers::SparseMatrix& A,
                      const TrilinosWrappers::MPI::Vector& rhs, TrilinosWrappers::MPI::Vector& x) {
  SolverControl control(1, 0);
  TrilinosWrappers::SolverDirect::AdditionalData data(false, "Amesos_Klu");
  TrilinosWrappers::SolverDirect direct(control, data);
  try {
    direct.solve(A, x, rhs);
  } catch (const std::exception& e) {
    throw SolverError(where() + "Amesos KLU failed (singular stiffness?): " + e.what());
  }
}

// CG with Trilinos ML AMG (PreconditionAMG, as in step-40); the six rigid-body modes are ML's
// near-null space ("null space: vectors").
int solve_amg_cg(const TrilinosWrappers::SparseMatrix& A, const TrilinosWrappers::MPI::Vector& rhs,
                 TrilinosWrappers::MPI::Vector& x, const DoFHandler<dim>& dof_handler,
                 const Mapping<dim>& mapping, const Eigen::Vector3d& centre, const FemOptions& o) {
  const IndexSet& owned = dof_handler.locally_owned_dofs();
  const double rhs_norm = rhs.l2_norm();
  // Six rigid-body modes (3 translations, 3 rotations about the centre) at the support points
  // of the locally owned DOFs, in ML's layout (mode-major, local row order).
  std::map<types::global_dof_index, Point<dim>> support;
  DoFTools::map_dofs_to_support_points(mapping, dof_handler, support);
  std::vector<IndexSet> comp_dofs;
  for (unsigned c = 0; c < dim; ++c) {
    std::vector<bool> bits(dim, false);
    bits[c] = true;
    comp_dofs.push_back(DoFTools::extract_dofs(dof_handler, ComponentMask(bits)));
  }
  const size_t n_local = owned.n_elements();
  std::vector<double> modes(6 * n_local, 0.0);
  for (size_t k = 0; k < n_local; ++k) {
    const auto dof = owned.nth_index_in_set(k);
    unsigned c = 0;
    while (c < dim && !comp_dofs[c].is_element(dof)) ++c;
    const auto& sp_pt = support.at(dof);
    const double X = sp_pt[0] - centre[0], Y = sp_pt[1] - centre[1], Z = sp_pt[2] - centre[2];
    modes[c * n_local + k] = 1;  // translation along c
    // rotations about x: (0,-Z,Y); about y: (Z,0,-X); about z: (-Y,X,0)
    const double rx[3] = {0, -Z, Y}, ry[3] = {Z, 0, -X}, rz[3] = {-Y, X, 0};
    modes[3 * n_local + k] = rx[c];
    modes[4 * n_local + k] = ry[c];
    modes[5 * n_local + k] = rz[c];
  }
  TrilinosWrappers::PreconditionAMG::AdditionalData data;
  data.elliptic = true;
  data.higher_order_elements = dof_handler.get_fe().degree > 1;
  data.n_cycles = 1;
  data.w_cycle = false;
  data.aggregation_threshold = 1e-4;
  data.smoother_sweeps = 2;  // Chebyshev degree
  data.smoother_type = "Chebyshev";
  data.coarse_type = "Amesos-KLU";
  data.output_details = false;
  DoFTools::extract_constant_modes(dof_handler, ComponentMask(dim, true), data.constant_modes);
  Teuchos::ParameterList list;
  std::unique_ptr<Epetra_MultiVector> constant_modes;
  data.set_parameters(list, constant_modes, A);
  list.set("PDE equations", 3);
  list.set("null space: type", "pre-computed");
  list.set("null space: dimension", 6);
  list.set("null space: vectors", modes.data());
  TrilinosWrappers::PreconditionAMG amg;
  amg.initialize(A, list);

  SolverControl control(static_cast<unsigned>(o.max_iterations), o.cg_rtol * rhs_norm);
  SolverCG<TrilinosWrappers::MPI::Vector> cg(control);
  try {
    cg.solve(A, x, rhs, amg);
  } catch (const SolverControl::NoConvergence& e) {
    std::ostringstream msg;
    msg << where() << "AMG-CG did not converge within " << o.max_iterations
        << " iterations (relative residual " << e.last_residual / rhs_norm << ", target "
        << o.cg_rtol << ", " << dof_handler.n_dofs() << " DOFs, Q" << dof_handler.get_fe().degree
        << ")";
    throw SolverError(msg.str());
  }
  return static_cast<int>(control.last_step());
}

}  // namespace

LinearSolveReport solve_linear_system(const TrilinosWrappers::SparseMatrix& A,
                                      const TrilinosWrappers::MPI::Vector& b,
                                      TrilinosWrappers::MPI::Vector& x, const DoFHandler<dim>& dofs,
                                      const Mapping<dim>& mapping, const Eigen::Vector3d& centre,
                                      const FemOptions& o, const bool spd) {
  const unsigned n_ranks = Utilities::MPI::n_mpi_processes(A.get_mpi_communicator());
  FemOptions::Solver which = o.solver;
  if (which == FemOptions::Solver::Auto)
    which = static_cast<long long>(dofs.n_dofs()) <= o.direct_max_dofs ? FemOptions::Solver::Direct
                                                                       : FemOptions::Solver::AmgCg;
  LinearSolveReport r;
  if (which == FemOptions::Solver::Direct && n_ranks == 1 && spd && solve_cholmod(A, b, x)) {
    r.solver = "direct-cholmod";
  } else if (which == FemOptions::Solver::Direct && n_ranks == 1) {
    r.solver = "direct-umfpack";
    solve_umfpack(A, b, x);
  } else if (which == FemOptions::Solver::Direct) {
    r.solver = "direct-amesos-klu";
    solve_amesos_klu(A, b, x);
  } else {
    r.solver = "amg-cg";
    r.iterations = solve_amg_cg(A, b, x, dofs, mapping, centre, o);
  }
  return r;
}

Eigen::MatrixX3d sample_displacements(const mesh::Problem& p, bool vertices_moved,
                                      const DoFHandler<dim>& dof_handler,
                                      const Mapping<dim>& mapping,
                                      const TrilinosWrappers::MPI::Vector& u,
                                      const Eigen::MatrixX3d& pts) {
  const auto& fe = dof_handler.get_fe();
  const unsigned n_ranks =
      Utilities::MPI::n_mpi_processes(dof_handler.get_triangulation().get_communicator());
  Eigen::MatrixX3d out = Eigen::MatrixX3d::Zero(pts.rows(), 3);
  // The brick corners themselves (every registry entry samples them) on one rank: coarse
  // vertices keep their index through refinement, so the values are read at their vertex DOFs
  // (RemotePointEvaluation's search costs 78 s for the 36k corners of a 32^3 mesh).
  const bool at_corners = n_ranks == 1 && !vertices_moved && pts.rows() == p.mesh.nodes.rows() &&
                          pts.rows() > 0 && (pts.array() == p.mesh.nodes.array()).all();
  if (at_corners) {
    const unsigned n_nodes = static_cast<unsigned>(p.mesh.num_nodes());
    std::vector<char> done(n_nodes, 0);
    for (const auto& cell : dof_handler.active_cell_iterators())
      for (unsigned v = 0; v < GeometryInfo<dim>::vertices_per_cell; ++v) {
        const unsigned vi = cell->vertex_index(v);
        if (vi >= n_nodes || done[vi]) continue;
        done[vi] = 1;
        for (unsigned k = 0; k < fe.n_dofs_per_vertex(); ++k) {
          const unsigned c = fe.system_to_component_index(v * fe.n_dofs_per_vertex() + k).first;
          out(vi, c) = u[cell->vertex_dof_index(v, k)];
        }
      }
    if (std::find(done.begin(), done.end(), 0) != done.end())
      throw SolverError(where() + "internal: a brick corner is no vertex of the triangulation");
  } else if (pts.rows() > 0) {
    std::vector<Point<dim>> points(static_cast<size_t>(pts.rows()));
    for (Eigen::Index i = 0; i < pts.rows(); ++i)
      points[static_cast<size_t>(i)] = Point<dim>(pts(i, 0), pts(i, 1), pts(i, 2));
    Utilities::MPI::RemotePointEvaluation<dim> rpe(1e-8);
    const auto values = VectorTools::point_values<dim>(mapping, dof_handler, u, points, rpe);
    if (!rpe.all_points_found()) {
      std::ostringstream msg;
      msg << where() << "some sample points lie outside the mesh";
      for (Eigen::Index i = 0; i < pts.rows(); ++i)
        if (!rpe.point_found(static_cast<unsigned>(i))) {
          msg << ", e.g. point " << i << " = (" << pts(i, 0) << ", " << pts(i, 1) << ", "
              << pts(i, 2) << ")";
          break;
        }
      throw InputError(msg.str());
    }
    for (Eigen::Index i = 0; i < pts.rows(); ++i)
      for (int c = 0; c < dim; ++c)
        out(i, c) = values[static_cast<size_t>(i)][static_cast<unsigned>(c)];
  }
  return out;
}

}  // namespace mssfem::fem_reference::detail
