// Natural modes of the deal.II reference: K phi = omega^2 M phi with the consistent mass
// matrix of Q_p, the Dirichlet DOFs eliminated, the lowest modes by ARPACK's shift-invert
// Lanczos (deal.II's ArpackSolver, mode 3) on a SparseDirectUMFPACK factorization of K.
#include <deal.II/base/mpi_remote_point_evaluation.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/arpack_solver.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparse_direct.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/numerics/vector_tools_evaluate.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <complex>
#include <map>
#include <numbers>
#include <numeric>
#include <sstream>

#include "assembly_kernels.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::fem_reference {
namespace {

using namespace dealii;
using detail::where;
constexpr int dim = 3;
using Clock = std::chrono::steady_clock;

// Values of DoF vectors at sample points: a point on a vertex of the triangulation (every
// model node when the reference mesh refines the model's) reads the vertex DOFs; the others go
// through one RemotePointEvaluation, set up once for all vectors.
class PointSampler {
 public:
  PointSampler(const Triangulation<dim>& tria, const Mapping<dim>& mapping,
               const DoFHandler<dim>& dofs, const Eigen::MatrixX3d& pts)
      : dofs_(dofs), n_(pts.rows()), vertex_dofs_(static_cast<size_t>(pts.rows())) {
    const double tol = 1e-9 * GridTools::diameter(tria);  // > 0: validated bricks
    auto key = [tol](const Point<dim>& x) {
      return std::array<long long, 3>{std::llround(x[0] / tol), std::llround(x[1] / tol),
                                      std::llround(x[2] / tol)};
    };
    std::map<std::array<long long, 3>, std::array<types::global_dof_index, 3>> at_vertex;
    const FiniteElement<dim>& fe = dofs.get_fe();
    for (const auto& cell : dofs.active_cell_iterators())
      for (unsigned v = 0; v < GeometryInfo<dim>::vertices_per_cell; ++v) {
        std::array<types::global_dof_index, 3> d{};
        for (unsigned k = 0; k < fe.n_dofs_per_vertex(); ++k)
          d[fe.system_to_component_index(v * fe.n_dofs_per_vertex() + k).first] =
              cell->vertex_dof_index(v, k);
        at_vertex.emplace(key(cell->vertex(v)), d);
      }
    std::vector<Point<dim>> rest;
    for (Eigen::Index i = 0; i < n_; ++i) {
      const Point<dim> x(pts(i, 0), pts(i, 1), pts(i, 2));
      if (auto it = at_vertex.find(key(x)); it != at_vertex.end()) {
        vertex_dofs_[static_cast<size_t>(i)] = it->second;
      } else {
        others_.push_back(i);
        rest.push_back(x);
      }
    }
    if (!rest.empty()) {
      rpe_.reinit(rest, tria, mapping);
      if (!rpe_.all_points_found())
        for (size_t k = 0; k < rest.size(); ++k)
          if (!rpe_.point_found(static_cast<unsigned>(k))) {
            const Eigen::Index i = others_[k];
            std::ostringstream msg;
            msg << where() << "sample point " << i << " = (" << pts(i, 0) << ", " << pts(i, 1)
                << ", " << pts(i, 2) << ") lies outside the mesh";
            throw InputError(msg.str());
          }
    }
  }

  Eigen::MatrixX3d sample(const Vector<double>& u) const {
    Eigen::MatrixX3d out(n_, 3);
    for (Eigen::Index i = 0; i < n_; ++i)
      for (int c = 0; c < dim; ++c) out(i, c) = u[vertex_dofs_[static_cast<size_t>(i)][c]];
    if (!others_.empty()) {
      const auto values = VectorTools::point_values<dim>(rpe_, dofs_, u);
      for (size_t k = 0; k < others_.size(); ++k)
        for (int c = 0; c < dim; ++c) out(others_[k], c) = values[k][static_cast<unsigned>(c)];
    }
    return out;
  }

 private:
  const DoFHandler<dim>& dofs_;
  Eigen::Index n_;
  std::vector<std::array<types::global_dof_index, 3>> vertex_dofs_;
  std::vector<Eigen::Index> others_;
  mutable Utilities::MPI::RemotePointEvaluation<dim> rpe_{1e-8};
};

FemModes run_modes(const mesh::Problem& p, const FemOptions& o, int n_modes,
                   const Eigen::MatrixX3d& pts) {
  const auto t0 = Clock::now();
  parallel::distributed::Triangulation<dim> tria(MPI_COMM_SELF);
  const detail::BoundaryIds ids = detail::build_triangulation(p, tria);
  if (o.refinements > 0) tria.refine_global(static_cast<unsigned>(o.refinements));
  if (o.vertex_transform)
    GridTools::transform(
        [&](const Point<dim>& x) {
          const Eigen::Vector3d y = o.vertex_transform(Eigen::Vector3d(x[0], x[1], x[2]));
          return Point<dim>(y[0], y[1], y[2]);
        },
        tria);
  const MappingQ<dim> mapping(1);
  const FESystem<dim> fe(FE_Q<dim>(static_cast<unsigned>(o.degree)), dim);
  DoFHandler<dim> dof_handler(tria);
  dof_handler.distribute_dofs(fe);
  const unsigned n = dof_handler.n_dofs();

  AffineConstraints<double> constraints;
  DoFTools::make_hanging_node_constraints(dof_handler, constraints);
  const auto prescribed = detail::prescribed_values(p, ids, mapping, dof_handler);
  for (const auto& entry : prescribed) constraints.add_line(entry.first);  // phi = 0 there
  constraints.close();
  const long long n_free = static_cast<long long>(n) - static_cast<long long>(prescribed.size());
  if (n_modes > n_free)
    throw InputError(where() + std::to_string(n_modes) + " modes requested, but Q" +
                     std::to_string(o.degree) + " r=" + std::to_string(o.refinements) +
                     " has only " + std::to_string(n_free) + " free DOFs");

  DynamicSparsityPattern dsp(n);
  DoFTools::make_sparsity_pattern(dof_handler, dsp, constraints, false);
  SparsityPattern sp;
  sp.copy_from(dsp);
  SparseMatrix<double> K(sp), M(sp);
  const double nu = p.material.nu, E = p.material.E;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
  FEValues<dim> fev(mapping, fe, quad, update_values | update_gradients | update_JxW_values);
  const unsigned ndpc = fe.n_dofs_per_cell();
  FullMatrix<double> ck(ndpc, ndpc), cm(ndpc, ndpc);
  std::vector<types::global_dof_index> local(ndpc);
  detail::IsotropicStiffness kernel(fe);
  for (const auto& cell : dof_handler.active_cell_iterators()) {
    fev.reinit(cell);
    kernel.cell_matrix(fev, lambda, mu, ck);
    kernel.cell_mass(fev, p.material.rho, cm);
    cell->get_dof_indices(local);
    constraints.distribute_local_to_global(ck, local, K);
    constraints.distribute_local_to_global(cm, local, M);
  }
  // A constrained DOF keeps a diagonal entry in K and M: its eigenvalue K_ii / M_ii is moved
  // 1e8 times above the largest diagonal ratio, out of reach of the shift-invert iteration.
  double ratio = 0;
  for (unsigned i = 0; i < n; ++i)
    if (!constraints.is_constrained(i)) ratio = std::max(ratio, K.diag_element(i) / M.diag_element(i));
  for (unsigned i = 0; i < n; ++i)
    if (constraints.is_constrained(i)) K.set(i, i, 1e8 * ratio * M.diag_element(i));

  SparseDirectUMFPACK inverse;
  inverse.initialize(K);
  // Lanczos runs on all n DOFs (the constrained ones sit far above): nev < ncv <= n.
  const unsigned ncv = std::min(n, static_cast<unsigned>(std::max(2 * n_modes + 2, 40)));
  SolverControl control(1000, 1e-11);
  ArpackSolver solver(control,
                      ArpackSolver::AdditionalData(ncv, ArpackSolver::largest_magnitude, true));
  solver.set_shift(0.0);
  std::vector<std::complex<double>> lambdas(static_cast<size_t>(n_modes));
  std::vector<Vector<double>> vectors(static_cast<size_t>(n_modes), Vector<double>(n));
  solver.solve(K, M, inverse, lambdas, vectors, static_cast<unsigned>(n_modes));

  std::vector<size_t> order(lambdas.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return lambdas[a].real() < lambdas[b].real(); });
  FemModes r;
  r.dofs = n;
  r.cells = static_cast<long long>(tria.n_active_cells());
  r.degree = o.degree;
  r.refinements = o.refinements;
  r.solver = "arpack-shift-invert/umfpack";
  r.omega2.resize(n_modes);
  r.frequency_hz.resize(n_modes);
  const PointSampler sampler(tria, mapping, dof_handler, pts);
  Vector<double> Mv(n);
  for (int j = 0; j < n_modes; ++j) {
    const size_t k = order[static_cast<size_t>(j)];
    Vector<double>& v = vectors[k];
    constraints.distribute(v);
    M.vmult(Mv, v);
    const double norm = std::sqrt(v * Mv);
    if (!(norm > 0) || !std::isfinite(lambdas[k].real()))
      throw SolverError(where() + "ARPACK returned a zero or non-finite mode " +
                        std::to_string(j));
    v /= norm;
    if (v.linfty_norm() > 0) {
      unsigned imax = 0;
      for (unsigned i = 0; i < n; ++i)
        if (std::abs(v[i]) > std::abs(v[imax])) imax = i;
      if (v[imax] < 0) v *= -1.0;
    }
    r.omega2[j] = lambdas[k].real();
    r.frequency_hz[j] = std::sqrt(std::max(r.omega2[j], 0.0)) / (2 * std::numbers::pi);
    r.shapes_at_points.push_back(sampler.sample(v));
  }
  r.iterations = static_cast<int>(control.last_step());
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

}  // namespace

FemModes solve_fem_modes(const mesh::Problem& problem, const FemOptions& options, int modes,
                         const Eigen::MatrixX3d& sample_points) {
  detail::ensure_mpi();
  detail::check_input(problem, options, sample_points);
  if (!(problem.material.rho > 0))
    throw InputError(where() + "density rho = " + std::to_string(problem.material.rho) +
                     " must be > 0 for a modal analysis");
  if (modes < 1) throw InputError(where() + "modes = " + std::to_string(modes) + " must be >= 1");
  if (options.distributed)
    throw InputError(where() + "the modal analysis runs on one rank (distributed = false)");
  try {
    return run_modes(problem, options, modes, sample_points);
  } catch (const InputError&) {
    throw;
  } catch (const SolverError&) {
    throw;
  } catch (const std::exception& e) {
    throw SolverError(where() + "deal.II/ARPACK failure in the modal analysis: " + e.what());
  }
}

}  // namespace mssfem::fem_reference
