// Dynamics of the deal.II reference with the consistent mass matrix of Q_p, the Dirichlet DOFs
// held at zero: natural modes K phi = omega^2 M phi by ARPACK's shift-invert Lanczos (deal.II's
// ArpackSolver, mode 3) on a CHOLMOD factorization of K, with the static response and modal
// participations of the body loads, and the transient response to suddenly applied body loads
// by Newmark average acceleration.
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
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/sparsity_pattern.h>
#include <deal.II/numerics/vector_tools_evaluate.h>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>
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
#include "problem_setup.hpp"

namespace mssfem::fem_reference {
namespace {

using namespace dealii;
using Clock = std::chrono::steady_clock;
using detail::dim;
using detail::where;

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

// Sparse Cholesky factorization (CHOLMOD supernodal, through Eigen) of a symmetric positive
// definite deal.II matrix, as the inverse operator deal.II's solvers take (vmult).
class CholmodInverse {
 public:
  CholmodInverse(const SparseMatrix<double>& A, const std::string& what) {
    std::vector<Eigen::Triplet<double>> lower;
    lower.reserve(A.n_nonzero_elements() / 2 + A.m());
    for (unsigned i = 0; i < A.m(); ++i)
      for (auto it = A.begin(i); it != A.end(i); ++it)
        if (it->column() <= i)
          lower.emplace_back(static_cast<int>(i), static_cast<int>(it->column()), it->value());
    Eigen::SparseMatrix<double> a(static_cast<Eigen::Index>(A.m()),
                                  static_cast<Eigen::Index>(A.n()));
    a.setFromTriplets(lower.begin(), lower.end());
    llt_.compute(a);
    if (llt_.info() != Eigen::Success)
      throw SolverError(where() + "CHOLMOD could not factorize " + what +
                        ": it is not positive definite (is the body held by a Dirichlet set?)");
  }
  void vmult(Vector<double>& x, const Vector<double>& b) const {
    const Eigen::Map<const Eigen::VectorXd> bb(b.begin(), static_cast<Eigen::Index>(b.size()));
    Eigen::Map<Eigen::VectorXd>(x.begin(), static_cast<Eigen::Index>(x.size())) = llt_.solve(bb);
  }

 private:
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> llt_;
};

// K, M and the body-force load f of Q_p on the problem's mesh, one rank, the Dirichlet DOFs
// homogeneous: their rows keep a diagonal entry, K's moved 1e8 times above the largest free
// K_ii / M_ii, so that they sit far above the spectrum (modes) and stay at ~0 (transient; set
// to exactly 0 by `constraints`).
struct MassStiffness {
  detail::ProblemSetup setup;  // on one rank, DoFs in deal.II's order
  const Triangulation<dim>& tria;
  const Mapping<dim>& mapping;
  const DoFHandler<dim>& dof_handler;
  AffineConstraints<double> constraints;  // hanging nodes + the Dirichlet DoFs held at 0
  SparsityPattern sp;
  SparseMatrix<double> K, M;
  Vector<double> f;  // int N (rho g + body force) dV, N
  unsigned n = 0;
  long long n_free = 0;

  MassStiffness(const mesh::Problem& p, const FemOptions& o)
      : setup(p, o, MPI_COMM_SELF, /*support_point_wise=*/false),
        tria(setup.tria),
        mapping(setup.mapping),
        dof_handler(setup.dof_handler),
        constraints(setup.constraints()) {
    const FESystem<dim>& fe = setup.fe;
    n = dof_handler.n_dofs();
    n_free = static_cast<long long>(n) - static_cast<long long>(setup.prescribed.size());

    DynamicSparsityPattern dsp(n);
    DoFTools::make_sparsity_pattern(dof_handler, dsp, constraints, false);
    sp.copy_from(dsp);
    K.reinit(sp);
    M.reinit(sp);
    f.reinit(n);
    const double lambda = p.material.lambda(), mu = p.material.mu();
    const Eigen::Vector3d gravity =
        p.gravity ? Eigen::Vector3d(p.material.rho * *p.gravity) : Eigen::Vector3d::Zero();
    const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
    FEValues<dim> fev(
        mapping, fe, quad,
        update_values | update_gradients | update_JxW_values | update_quadrature_points);
    const unsigned ndpc = fe.n_dofs_per_cell();
    FullMatrix<double> ck(ndpc, ndpc), cm(ndpc, ndpc);
    Vector<double> cf(ndpc);
    std::vector<types::global_dof_index> local(ndpc);
    detail::IsotropicStiffness kernel(fe);
    for (const auto& cell : dof_handler.active_cell_iterators()) {
      fev.reinit(cell);
      kernel.cell_matrix(fev, lambda, mu, ck);
      kernel.cell_mass(fev, p.material.rho, cm);
      cf = 0;
      for (unsigned q = 0; q < quad.size(); ++q) {
        Eigen::Vector3d b = gravity;
        if (p.body_force) {
          const auto& x = fev.quadrature_point(q);
          b += p.body_force(Eigen::Vector3d(x[0], x[1], x[2]));
        }
        for (unsigned i = 0; i < ndpc; ++i)
          cf(i) += fev.shape_value(i, q) * b[kernel.component(i)] * fev.JxW(q);
      }
      cell->get_dof_indices(local);
      constraints.distribute_local_to_global(ck, local, K);
      constraints.distribute_local_to_global(cm, local, M);
      constraints.distribute_local_to_global(cf, local, f);
    }
    double ratio = 0;
    for (unsigned i = 0; i < n; ++i)
      if (!constraints.is_constrained(i))
        ratio = std::max(ratio, K.diag_element(i) / M.diag_element(i));
    for (unsigned i = 0; i < n; ++i)
      if (constraints.is_constrained(i)) K.set(i, i, 1e8 * ratio * M.diag_element(i));
  }
};

FemModes run_modes(const mesh::Problem& p, const FemOptions& o, int n_modes,
                   const Eigen::MatrixX3d& pts) {
  const auto t0 = Clock::now();
  MassStiffness sys(p, o);
  const unsigned n = sys.n;
  const long long n_free = sys.n_free;
  if (n_modes > n_free)
    throw InputError(where() + std::to_string(n_modes) + " modes requested, but Q" +
                     std::to_string(o.degree) + " r=" + std::to_string(o.refinements) +
                     " has only " + std::to_string(n_free) + " free DOFs");
  const SparseMatrix<double>& K = sys.K;
  const SparseMatrix<double>& M = sys.M;
  AffineConstraints<double>& constraints = sys.constraints;

  const CholmodInverse inverse(K, "the stiffness matrix");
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
  r.cells = static_cast<long long>(sys.tria.n_active_cells());
  r.degree = o.degree;
  r.refinements = o.refinements;
  r.solver = "arpack-shift-invert/cholmod";
  r.omega2.resize(n_modes);
  r.frequency_hz.resize(n_modes);
  r.participation.resize(n_modes);
  const PointSampler sampler(sys.tria, sys.mapping, sys.dof_handler, pts);
  Vector<double> u_static(n);
  inverse.vmult(u_static, sys.f);
  constraints.distribute(u_static);
  r.static_at_points = sampler.sample(u_static);
  Vector<double> Mv(n);
  for (int j = 0; j < n_modes; ++j) {
    const size_t k = order[static_cast<size_t>(j)];
    Vector<double>& v = vectors[k];
    constraints.distribute(v);
    M.vmult(Mv, v);
    const double norm = std::sqrt(v * Mv);
    if (!(norm > 0) || !std::isfinite(lambdas[k].real()))
      throw SolverError(where() + "ARPACK returned a zero or non-finite mode " + std::to_string(j));
    v /= norm;
    if (v.linfty_norm() > 0) {
      unsigned imax = 0;
      for (unsigned i = 0; i < n; ++i)
        if (std::abs(v[i]) > std::abs(v[imax])) imax = i;
      if (v[imax] < 0) v *= -1.0;
    }
    r.participation[j] = v * sys.f;
    r.omega2[j] = lambdas[k].real();
    r.frequency_hz[j] = std::sqrt(std::max(r.omega2[j], 0.0)) / (2 * std::numbers::pi);
    r.shapes_at_points.push_back(sampler.sample(v));
  }
  r.iterations = static_cast<int>(control.last_step());
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

FemTransient run_transient(const mesh::Problem& p, const FemOptions& o, const TransientOptions& to,
                           const Eigen::MatrixX3d& pts) {
  const auto t0 = Clock::now();
  MassStiffness sys(p, o);
  const double dt = to.dt;
  // Newmark average acceleration: (K + 4/dt^2 M) u1 = f + M (4/dt^2 u0 + 4/dt v0 + a0),
  // a1 = 4/dt^2 (u1 - u0) - 4/dt v0 - a0, v1 = v0 + dt/2 (a0 + a1); from rest, a0 = M^-1 f.
  SparseMatrix<double> A(sys.sp);
  A.copy_from(sys.K);
  A.add(4 / (dt * dt), sys.M);
  const CholmodInverse solveA(A, "the Newmark matrix K + 4 M / dt^2");
  const CholmodInverse solveM(sys.M, "the mass matrix");
  const unsigned n = sys.n;
  Vector<double> u(n), v(n), a(n), u1(n), rhs(n), tmp(n), Ku(n), Mv(n);
  solveM.vmult(a, sys.f);
  sys.constraints.set_zero(a);
  const PointSampler sampler(sys.tria, sys.mapping, sys.dof_handler, pts);
  const int records = to.steps / to.record_every + 1;
  FemTransient r;
  r.time.resize(records);
  r.u_at_points.resize(records, 3 * pts.rows());
  if (to.energy) {
    r.energy.resize(records);
    r.strain_energy.resize(records);
  }
  int k = 0;
  auto record = [&](int step) {
    const Eigen::MatrixX3d s = sampler.sample(u);
    r.time(k) = step * dt;
    for (Eigen::Index i = 0; i < pts.rows(); ++i) r.u_at_points.block<1, 3>(k, 3 * i) = s.row(i);
    if (!s.allFinite())
      throw SolverError(where() + "transient: non-finite state at step " + std::to_string(step));
    if (to.energy) {
      sys.K.vmult(Ku, u);
      sys.M.vmult(Mv, v);
      r.strain_energy(k) = 0.5 * (u * Ku);
      r.energy(k) = 0.5 * (v * Mv) + r.strain_energy(k) - (sys.f * u);
    }
    ++k;
  };
  record(0);
  const double c0 = 4 / (dt * dt), c1 = 4 / dt;
  for (int step = 1; step <= to.steps; ++step) {
    tmp = u;
    tmp *= c0;
    tmp.add(c1, v);
    tmp += a;
    sys.M.vmult(rhs, tmp);
    rhs += sys.f;
    sys.constraints.set_zero(rhs);
    solveA.vmult(u1, rhs);
    sys.constraints.set_zero(u1);
    // a1 = c0 (u1 - u) - c1 v - a, v1 = v + dt/2 (a + a1)
    tmp = u1;
    tmp -= u;
    tmp *= c0;
    tmp.add(-c1, v);
    tmp -= a;
    v.add(0.5 * dt, a);
    v.add(0.5 * dt, tmp);
    a = tmp;
    u = u1;
    if (step % to.record_every == 0) record(step);
  }
  r.dofs = n;
  r.degree = o.degree;
  r.refinements = o.refinements;
  r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  return r;
}

// What both dynamic analyses require beyond solve_fem's checks: a mass, and one rank.
void check_dynamics_input(const mesh::Problem& p, const FemOptions& o,
                          const Eigen::MatrixX3d& points, const std::string& what) {
  detail::ensure_mpi();
  detail::check_input(p, o, points);
  if (!(p.material.rho > 0))
    throw InputError(where() + "density rho = " + std::to_string(p.material.rho) +
                     " must be > 0 for a " + what);
  if (o.distributed)
    throw InputError(where() + "the " + what + " runs on one rank (distributed = false)");
}

}  // namespace

FemModes solve_fem_modes(const mesh::Problem& problem, const FemOptions& options, int modes,
                         const Eigen::MatrixX3d& sample_points) {
  check_dynamics_input(problem, options, sample_points, "modal analysis");
  if (modes < 1) throw InputError(where() + "modes = " + std::to_string(modes) + " must be >= 1");
  return detail::translating_errors("deal.II/ARPACK/CHOLMOD failure in the modal analysis", [&] {
    return run_modes(problem, options, modes, sample_points);
  });
}

FemTransient solve_fem_transient(const mesh::Problem& problem, const FemOptions& options,
                                 const TransientOptions& transient,
                                 const Eigen::MatrixX3d& sample_points) {
  check_dynamics_input(problem, options, sample_points, "transient analysis");
  if (!(transient.dt > 0) || !std::isfinite(transient.dt))
    throw InputError(where() + "transient time step dt = " + std::to_string(transient.dt) +
                     " s must be > 0");
  if (transient.steps < 0 || transient.record_every < 1)
    throw InputError(where() + "transient steps = " + std::to_string(transient.steps) +
                     " must be >= 0 and record_every = " + std::to_string(transient.record_every) +
                     " >= 1");
  if (!problem.tractions.empty() || !problem.point_loads.empty())
    throw InputError(where() +
                     "the transient reference takes body loads only (gravity, body "
                     "force): the problem has surface tractions or point loads");
  for (const auto& d : problem.dirichlet)
    if (d.field || !d.value.isZero())
      throw InputError(where() + "the transient reference holds the Dirichlet set '" + d.set +
                       "' at zero; it has a non-zero prescribed value");
  return detail::translating_errors("deal.II failure in the transient analysis", [&] {
    return run_transient(problem, options, transient, sample_points);
  });
}

}  // namespace mssfem::fem_reference
