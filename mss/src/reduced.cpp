// Dirichlet elimination and linear solves (CHOLMOD, UMFPACK, CG/BiCGSTAB, dense pseudo-inverse).
#include "mssfem/mss/reduced.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>
#include <Eigen/SVD>
#include <Eigen/UmfPackSupport>
#include <algorithm>
#include <cmath>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

ReducedSystem::ReducedSystem(int n, std::vector<int> fixed) : n_(n), fixed_(std::move(fixed)) {
  map_.assign(static_cast<size_t>(n), 0);
  for (size_t i = 0; i < fixed_.size(); ++i)
    map_[static_cast<size_t>(fixed_[i])] = -static_cast<int>(i) - 1;
  for (int d = 0; d < n; ++d)
    if (map_[static_cast<size_t>(d)] == 0) {
      map_[static_cast<size_t>(d)] = static_cast<int>(free_.size());
      free_.push_back(d);
    }
}

Eigen::VectorXd ReducedSystem::gather(const Eigen::VectorXd& v) const {
  Eigen::VectorXd r(num_free());
  for (size_t i = 0; i < free_.size(); ++i) r(static_cast<Eigen::Index>(i)) = v(free_[i]);
  return r;
}

Eigen::VectorXd ReducedSystem::gather_fixed(const Eigen::VectorXd& v) const {
  Eigen::VectorXd r(static_cast<Eigen::Index>(fixed_.size()));
  for (size_t i = 0; i < fixed_.size(); ++i) r(static_cast<Eigen::Index>(i)) = v(fixed_[i]);
  return r;
}

Eigen::VectorXd ReducedSystem::scatter(const Eigen::VectorXd& vf) const {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(n_);
  for (size_t i = 0; i < free_.size(); ++i) v(free_[i]) = vf(static_cast<Eigen::Index>(i));
  return v;
}

SparseMatrix ReducedSystem::extract_ff(const SparseMatrix& K) const {
  const int nf = num_free();
  if (!K.isCompressed() || K.rows() != n_ || K.cols() != n_) {
    std::vector<Eigen::Triplet<double>> t;
    t.reserve(static_cast<size_t>(K.nonZeros()));
    for (int c = 0; c < K.outerSize(); ++c) {
      const int fc = map_[static_cast<size_t>(c)];
      if (fc < 0) continue;
      for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
        const int fr = map_[static_cast<size_t>(it.row())];
        if (fr >= 0) t.emplace_back(fr, fc, it.value());
      }
    }
    SparseMatrix A(nf, nf);
    A.setFromTriplets(t.begin(), t.end());
    return A;
  }
  const long long nnz = K.nonZeros();
  const auto same = [&](const FFCache& c) {
    return static_cast<long long>(c.inner.size()) == nnz &&
           std::equal(c.outer.begin(), c.outer.end(), K.outerIndexPtr()) &&
           std::equal(c.inner.begin(), c.inner.end(), K.innerIndexPtr());
  };
  if (!ff_cache_ || !same(*ff_cache_)) {
    // Columns in order, rows sorted within a column: the reduced matrix is built compressed.
    auto c = std::make_shared<FFCache>();
    c->outer.assign(K.outerIndexPtr(), K.outerIndexPtr() + n_ + 1);
    c->inner.assign(K.innerIndexPtr(), K.innerIndexPtr() + nnz);
    std::vector<int> outer(static_cast<size_t>(nf) + 1, 0), inner;
    inner.reserve(static_cast<size_t>(nnz));
    c->src.reserve(static_cast<size_t>(nnz));
    for (int col = 0; col < n_; ++col) {
      const int fc = map_[static_cast<size_t>(col)];
      if (fc < 0) continue;
      for (int k = K.outerIndexPtr()[col]; k < K.outerIndexPtr()[col + 1]; ++k) {
        const int fr = map_[static_cast<size_t>(K.innerIndexPtr()[k])];
        if (fr < 0) continue;
        inner.push_back(fr);
        c->src.push_back(k);
      }
      outer[static_cast<size_t>(fc) + 1] = static_cast<int>(inner.size());
    }
    c->A.resize(nf, nf);
    c->A.makeCompressed();
    c->A.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
    std::copy(outer.begin(), outer.end(), c->A.outerIndexPtr());
    std::copy(inner.begin(), inner.end(), c->A.innerIndexPtr());
    ff_cache_ = std::move(c);
  }
  const FFCache& c = *ff_cache_;
  SparseMatrix A = c.A;
  double* v = A.valuePtr();
  const double* kv = K.valuePtr();
  const long long m = static_cast<long long>(c.src.size());
#pragma omp parallel for schedule(static) if (m > 100000)
  for (long long t = 0; t < m; ++t) v[t] = kv[c.src[static_cast<size_t>(t)]];
  return A;
}

SparseMatrix symmetric_part(const SparseMatrix& A) {
  const SparseMatrix At = A.transpose();
  SparseMatrix S = A + At;
  S *= 0.5;
  return S;
}

SparseMatrix ReducedSystem::extract_fd(const SparseMatrix& K) const {
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < K.outerSize(); ++c) {
    const int dc = map_[static_cast<size_t>(c)];
    if (dc >= 0) continue;
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
      const int fr = map_[static_cast<size_t>(it.row())];
      if (fr >= 0) t.emplace_back(fr, -dc - 1, it.value());
    }
  }
  SparseMatrix A(num_free(), static_cast<Eigen::Index>(fixed_.size()));
  A.setFromTriplets(t.begin(), t.end());
  return A;
}

bool numerically_symmetric(const SparseMatrix& A, double rel) {
  const SparseMatrix At = A.transpose();
  const SparseMatrix D = A - At;
  double amax = 0, dmax = 0;
  for (int c = 0; c < A.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(A, c); it; ++it)
      amax = std::max(amax, std::abs(it.value()));
  for (int c = 0; c < D.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(D, c); it; ++it)
      dmax = std::max(dmax, std::abs(it.value()));
  return dmax <= rel * amax;
}

struct LinearSolve::Impl {
  LinearSolver requested;
  StaticOptions opt;
  bool pinv = false;
  enum Kind { none, cholmod, umfpack, cg, bicgstab, dense, external } kind = none;
  Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> chol;
  Eigen::UmfPackLU<SparseMatrix> lu;
  Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower | Eigen::Upper,
                           Eigen::IncompleteCholesky<double>>
      cgs;
  Eigen::BiCGSTAB<SparseMatrix, Eigen::IncompleteLUT<double>> bicg;
  Eigen::MatrixXd pinv_matrix;
  SparseMatrix A;
  bool chol_analysed = false, lu_analysed = false;
};

LinearSolve::LinearSolve(LinearSolver kind, const StaticOptions& opt, bool pseudo_inverse)
    : impl_(std::make_unique<Impl>()) {
  impl_->requested = kind;
  impl_->opt = opt;
  impl_->pinv = pseudo_inverse;
  impl_->chol.cholmod().print = 0;  // indefinite tangents fall back to UMFPACK silently
}
LinearSolve::~LinearSolve() = default;

std::string LinearSolve::name() const {
  const auto m_external_name = [this] {
    return impl_->opt.external ? impl_->opt.external->name() : std::string("external");
  };
  switch (impl_->kind) {
    case Impl::cholmod:
      return "cholmod";
    case Impl::umfpack:
      return "umfpack";
    case Impl::cg:
      return "cg";
    case Impl::bicgstab:
      return "bicgstab";
    case Impl::dense:
      return "pinv";
    case Impl::external:
      return m_external_name();
    case Impl::none:
      break;
  }
  return "none";
}

void LinearSolve::factor(const SparseMatrix& A_in, const std::string& where) {
  Impl& m = *impl_;
  // UmfPackLU keeps a reference to the factored matrix (its solve refines with A): factor the
  // stored copy, which lives until the next factor().
  m.A = A_in;
  m.A.makeCompressed();
  const SparseMatrix& A = m.A;
  if (m.pinv) {
    m.kind = Impl::dense;
    Eigen::BDCSVD<Eigen::MatrixXd> svd(Eigen::MatrixXd(A),
                                       Eigen::ComputeThinU | Eigen::ComputeThinV);
    const Eigen::VectorXd& s = svd.singularValues();
    Eigen::VectorXd inv = Eigen::VectorXd::Zero(s.size());
    for (Eigen::Index i = 0; i < s.size(); ++i)
      if (s(i) > 1e-9 * s(0)) inv(i) = 1 / s(i);  // truncated: minimum-norm step
    m.pinv_matrix = svd.matrixV() * inv.asDiagonal() * svd.matrixU().transpose();
    return;
  }
  if (m.requested == LinearSolver::external) {
    if (!m.opt.external)
      throw InputError("solve_static: linear solver `external` without StaticOptions::external");
    m.opt.external->factor(A);
    m.kind = Impl::external;
    return;
  }
  const bool sym = numerically_symmetric(A);
  const auto use_lu = [&] {
    if (!m.lu_analysed) {
      m.lu.analyzePattern(A);
      m.lu_analysed = true;
    }
    m.lu.factorize(A);
    if (m.lu.info() != Eigen::Success) {
      throw SolverError("solve_static: " + where +
                        ": UMFPACK could not factor the reduced tangent (singular matrix)");
    }
    m.kind = Impl::umfpack;
  };
  switch (m.requested) {
    case LinearSolver::iterative:
      if (sym) {
        m.cgs.setTolerance(m.opt.iterative_tol);
        m.cgs.setMaxIterations(m.opt.iterative_max_iterations);
        m.cgs.compute(A);
        m.kind = Impl::cg;
      } else {
        m.bicg.setTolerance(m.opt.iterative_tol);
        m.bicg.setMaxIterations(m.opt.iterative_max_iterations);
        m.bicg.compute(A);
        m.kind = Impl::bicgstab;
      }
      if ((m.kind == Impl::cg ? m.cgs.info() : m.bicg.info()) != Eigen::Success) {
        throw SolverError("solve_static: " + where + ": incomplete factorization failed");
      }
      return;
    case LinearSolver::umfpack:
      use_lu();
      return;
    case LinearSolver::external:  // handled above
    case LinearSolver::automatic:
    case LinearSolver::symmetrized:  // the caller passes the symmetric part
    case LinearSolver::cholmod:
      if (!sym && m.requested != LinearSolver::cholmod) {
        use_lu();
        return;
      }
      if (!sym) {
        throw SolverError("solve_static: " + where +
                          ": CHOLMOD requested but the reduced tangent is not symmetric (use "
                          "umfpack or automatic)");
      }
      if (!m.chol_analysed) {
        m.chol.analyzePattern(A);
        m.chol_analysed = true;
      }
      m.chol.factorize(A);
      if (m.chol.info() == Eigen::Success) {
        m.kind = Impl::cholmod;
      } else {
        use_lu();  // not positive definite (e.g. compression): unsymmetric-capable LU
      }
      return;
  }
}

Eigen::VectorXd LinearSolve::solve(const Eigen::VectorXd& b, const std::string& where) {
  Impl& m = *impl_;
  Eigen::VectorXd x;
  switch (m.kind) {
    case Impl::dense:
      return m.pinv_matrix * b;
    case Impl::cholmod:
      x = m.chol.solve(b);
      break;
    case Impl::umfpack:
      x = m.lu.solve(b);
      break;
    case Impl::cg:
      x = m.cgs.solve(b);
      if (m.cgs.info() != Eigen::Success)
        throw SolverError("solve_static: " + where + ": CG did not converge in " +
                          std::to_string(m.cgs.iterations()) + " iterations");
      break;
    case Impl::bicgstab:
      x = m.bicg.solve(b);
      if (m.bicg.info() != Eigen::Success)
        throw SolverError("solve_static: " + where + ": BiCGSTAB did not converge in " +
                          std::to_string(m.bicg.iterations()) + " iterations");
      break;
    case Impl::external:
      x = m.opt.external->solve(b);
      break;
    case Impl::none:
      throw SolverError("solve_static: solve before factor");
  }
  const double bn = b.norm();
  const double rel = bn > 0 ? (m.A * x - b).norm() / bn : 0.0;
  if (!x.allFinite() || rel > 1e-6) {
    throw SolverError("solve_static: " + where +
                      ": the reduced tangent is singular or ill-conditioned (relative linear "
                      "residual " +
                      std::to_string(rel) +
                      "); the mesh may have zero-energy "
                      "modes (model.md section 5)");
  }
  return x;
}

}  // namespace mssfem::mss
