// Dirichlet elimination and linear solves (CHOLMOD, UMFPACK, CG/BiCGSTAB, dense pseudo-inverse).
#include "mssfem/mss/solvers/reduced.hpp"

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

namespace {

/// Nonzeros of K up to which extract_ff_rows_into keeps each reduced entry's position in K
/// (8 bytes per entry with its column: 130 MB at the cap, about 2e5 DOFs). Larger tangents
/// find each entry by binary search instead (~1 s per extraction at 1e6 bricks, where the
/// positions would take 3.4 GB; at 2.6e5 bricks the kept positions raised the peak memory by
/// 1.3 GB, which the bench's 1e6 estimate then scaled past the RAM).
constexpr long long kMaxRowSlots = 1LL << 24;

/// 64-bit FNV-1a hash of a compressed sparse pattern (outer then inner indices).
unsigned long long pattern_fingerprint(const SparseMatrix& K) {
  // FNV-1a over 8 interleaved lanes (independent multiply chains), then over the lanes.
  unsigned long long h[8];
  for (auto& v : h) v = 1469598103934665603ULL;
  const auto mix = [&h](const int* p, long long m) {
    for (long long i = 0; i < m; ++i) {
      unsigned long long& v = h[i & 7];
      v ^= static_cast<unsigned int>(p[i]);
      v *= 1099511628211ULL;
    }
  };
  mix(K.outerIndexPtr(), K.outerSize() + 1);
  mix(K.innerIndexPtr(), K.nonZeros());
  unsigned long long r = 1469598103934665603ULL;
  for (unsigned long long v : h) r = (r ^ v) * 1099511628211ULL;
  return r;
}

/// (S + S^T) / 2 in place for a structurally symmetric compressed S; false (S partly
/// modified) if some (r, c) has no (c, r).
bool average_pairs_in_place(SparseMatrix& S) {
  const int* outer = S.outerIndexPtr();
  const int* inner = S.innerIndexPtr();
  double* v = S.valuePtr();
  bool ok = true;
  // Each pair is read and written only by the thread owning its lower column.
#pragma omp parallel for schedule(dynamic, 1024) reduction(&& : ok)
  for (int c = 0; c < static_cast<int>(S.cols()); ++c)
    for (int k = outer[c]; k < outer[c + 1]; ++k) {
      const int r = inner[k];
      if (r <= c) continue;
      const int* b = inner + outer[r];
      const int* e = inner + outer[r + 1];
      const int* f = std::lower_bound(b, e, c);
      if (f == e || *f != c) {
        ok = false;
        continue;
      }
      const double m = (v[k] + v[f - inner]) * 0.5;
      v[k] = m;
      v[f - inner] = m;
    }
  return ok;
}

}  // namespace

// Eigen 3.4's SparseMatrix has no move constructor or move assignment: a returned matrix is
// copied unless the return is elided. The functions below that return a matrix return one
// named object on every path (NRVO), and hand matrices on with swap(), never std::move.

SparseMatrix ReducedSystem::extract_ff(const SparseMatrix& K) const {
  const int nf = num_free();
  SparseMatrix A(nf, nf);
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
    A.setFromTriplets(t.begin(), t.end());
    return A;
  }
  const long long nnz = K.nonZeros();
  const unsigned long long h = pattern_fingerprint(K);
  if (!ff_cache_ || ff_cache_->nnz != nnz || ff_cache_->fingerprint != h) {
    // Columns in order, rows sorted within a column: the reduced matrix is built compressed.
    auto c = std::make_shared<FFCache>();
    c->nnz = nnz;
    c->fingerprint = h;
    c->outer.assign(static_cast<size_t>(nf) + 1, 0);
    c->inner.reserve(static_cast<size_t>(nnz));
    c->src.reserve(static_cast<size_t>(nnz));
    for (int col = 0; col < n_; ++col) {
      const int fc = map_[static_cast<size_t>(col)];
      if (fc < 0) continue;
      for (int k = K.outerIndexPtr()[col]; k < K.outerIndexPtr()[col + 1]; ++k) {
        const int fr = map_[static_cast<size_t>(K.innerIndexPtr()[k])];
        if (fr < 0) continue;
        c->inner.push_back(fr);
        c->src.push_back(k);
      }
      c->outer[static_cast<size_t>(fc) + 1] = static_cast<int>(c->inner.size());
    }
    c->inner.shrink_to_fit();
    c->src.shrink_to_fit();
    ff_cache_ = std::move(c);
  }
  const FFCache& c = *ff_cache_;
  A.makeCompressed();
  A.resizeNonZeros(static_cast<Eigen::Index>(c.inner.size()));
  std::copy(c.outer.begin(), c.outer.end(), A.outerIndexPtr());
  std::copy(c.inner.begin(), c.inner.end(), A.innerIndexPtr());
  double* v = A.valuePtr();
  const double* kv = K.valuePtr();
  const long long m = static_cast<long long>(c.src.size());
#pragma omp parallel for schedule(static) if (m > 100000)
  for (long long t = 0; t < m; ++t) v[t] = kv[c.src[static_cast<size_t>(t)]];
  return A;
}

SparseMatrix symmetric_part(const SparseMatrix& A) {
  SparseMatrix S = A;
  if (!S.isCompressed() || S.rows() != S.cols() || !average_pairs_in_place(S)) {
    const SparseMatrix At = A.transpose();
    SparseMatrix T = A + At;
    T *= 0.5;
    S.swap(T);
  }
  return S;
}

SparseMatrix symmetric_part(const RowMajorMatrix& A) {
  // A's rows read as columns are A^T, whose symmetric part is A's.
  SparseMatrix S(A.cols(), A.rows());
  bool done = false;
  if (A.isCompressed() && A.rows() == A.cols()) {
    S.makeCompressed();
    S.resizeNonZeros(A.nonZeros());
    std::copy(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1, S.outerIndexPtr());
    std::copy(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros(), S.innerIndexPtr());
    std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), S.valuePtr());
    done = average_pairs_in_place(S);
  }
  if (!done) {
    SparseMatrix T = symmetric_part(SparseMatrix(A));
    S.swap(T);
  }
  return S;
}

RowMajorMatrix ReducedSystem::extract_ff_rows(const SparseMatrix& K) const {
  RowMajorMatrix A;
  extract_ff_rows_into(K, A);
  return A;
}

std::shared_ptr<ReducedSystem::FFRowCache> ReducedSystem::ff_row_pattern(
    const SparseMatrix& K, unsigned long long fingerprint) const {
  const int nf = num_free();
  const int* ko = K.outerIndexPtr();
  const int* ki = K.innerIndexPtr();
  const long long nnz = K.nonZeros();
  auto c = std::make_shared<FFRowCache>();
  c->nnz = nnz;
  c->fingerprint = fingerprint;
  c->outer.assign(static_cast<size_t>(nf) + 1, 0);
  if (nnz <= kMaxRowSlots) {
    // K[free, free] transposed by counting (free columns in order, so each row's columns
    // come out sorted), keeping each entry's position in K; then structural symmetry: row i
    // must have the pattern of column i.
    for (int j = 0; j < nf; ++j) {
      const int col = free_[static_cast<size_t>(j)];
      for (int k = ko[col]; k < ko[col + 1]; ++k) {
        const int i = map_[static_cast<size_t>(ki[k])];
        if (i >= 0) ++c->outer[static_cast<size_t>(i) + 1];
      }
    }
    for (int i = 0; i < nf; ++i)
      c->outer[static_cast<size_t>(i) + 1] += c->outer[static_cast<size_t>(i)];
    c->cols.resize(static_cast<size_t>(c->outer.back()));
    c->src.resize(static_cast<size_t>(c->outer.back()));
    std::vector<int> next(c->outer.begin(), c->outer.end() - 1);
    for (int j = 0; j < nf; ++j) {
      const int col = free_[static_cast<size_t>(j)];
      for (int k = ko[col]; k < ko[col + 1]; ++k) {
        const int i = map_[static_cast<size_t>(ki[k])];
        if (i < 0) continue;
        const size_t t = static_cast<size_t>(next[static_cast<size_t>(i)]++);
        c->cols[t] = j;
        c->src[t] = k;
      }
    }
    bool sym = true;
#pragma omp parallel for schedule(static) reduction(&& : sym)
    for (int i = 0; i < nf; ++i) {
      const int col = free_[static_cast<size_t>(i)];
      int t = c->outer[static_cast<size_t>(i)];
      const int end = c->outer[static_cast<size_t>(i) + 1];
      for (int k = ko[col]; k < ko[col + 1] && sym; ++k) {
        const int r = map_[static_cast<size_t>(ki[k])];
        if (r < 0) continue;
        sym = t < end && c->cols[static_cast<size_t>(t++)] == r;
      }
      sym = sym && t == end;
    }
    c->symmetric_pattern = sym;
  } else {
    // Row i of K[free, free] has the pattern of column i (structural symmetry); its value at
    // column j sits in column j of K, row i (found by binary search on each extraction).
#pragma omp parallel for schedule(static)
    for (int i = 0; i < nf; ++i) {
      const int col = free_[static_cast<size_t>(i)];
      int cnt = 0;
      for (int k = ko[col]; k < ko[col + 1]; ++k) cnt += map_[static_cast<size_t>(ki[k])] >= 0;
      c->outer[static_cast<size_t>(i) + 1] = cnt;
    }
    for (int i = 0; i < nf; ++i)
      c->outer[static_cast<size_t>(i) + 1] += c->outer[static_cast<size_t>(i)];
    bool sym = true;
#pragma omp parallel for schedule(dynamic, 1024) reduction(&& : sym)
    for (int i = 0; i < nf; ++i) {
      const int row = free_[static_cast<size_t>(i)];
      for (int k = ko[row]; k < ko[row + 1]; ++k) {
        const int j = ki[k];
        if (map_[static_cast<size_t>(j)] < 0) continue;
        const int* f = std::lower_bound(ki + ko[j], ki + ko[j + 1], row);
        if (f == ki + ko[j + 1] || *f != row) sym = false;
      }
    }
    c->symmetric_pattern = sym;
  }
  return c;
}

bool ReducedSystem::extract_ff_rows_into(const SparseMatrix& K, RowMajorMatrix& A) const {
  const int nf = num_free();
  const auto fallback = [&] {
    RowMajorMatrix T(extract_ff(K));
    A.swap(T);
    return false;
  };
  if (!K.isCompressed() || K.rows() != n_ || K.cols() != n_) return fallback();
  const int* ko = K.outerIndexPtr();
  const int* ki = K.innerIndexPtr();
  const long long nnz = K.nonZeros();
  const unsigned long long h = pattern_fingerprint(K);
  if (!ff_row_cache_ || ff_row_cache_->nnz != nnz || ff_row_cache_->fingerprint != h)
    ff_row_cache_ = ff_row_pattern(K, h);
  const FFRowCache& c = *ff_row_cache_;
  if (!c.symmetric_pattern) return fallback();
  const bool kept = A.rows() == nf && A.cols() == nf && A.isCompressed() &&
                    A.nonZeros() == c.outer.back() &&
                    std::equal(c.outer.begin(), c.outer.end(), A.outerIndexPtr()) &&
                    (c.src.empty() || std::equal(c.cols.begin(), c.cols.end(), A.innerIndexPtr()));
  if (!kept) {
    RowMajorMatrix T(nf, nf);
    A.swap(T);
    A.makeCompressed();
    A.resizeNonZeros(static_cast<Eigen::Index>(c.outer.back()));
    std::copy(c.outer.begin(), c.outer.end(), A.outerIndexPtr());
    std::copy(c.cols.begin(), c.cols.end(), A.innerIndexPtr());  // nothing above the cap
  }
  int* ai = A.innerIndexPtr();
  double* av = A.valuePtr();
  const double* kv = K.valuePtr();
  const long long na = c.outer.back();
  if (!c.src.empty()) {
#pragma omp parallel for schedule(static) if (na > 200000)
    for (long long t = 0; t < na; ++t) av[t] = kv[c.src[static_cast<size_t>(t)]];
    return kept;
  }
  bool same = kept;
#pragma omp parallel for schedule(dynamic, 1024) reduction(&& : same)
  for (int i = 0; i < nf; ++i) {
    const int row = free_[static_cast<size_t>(i)];
    int t = c.outer[static_cast<size_t>(i)];
    for (int k = ko[row]; k < ko[row + 1]; ++k) {
      const int fj = map_[static_cast<size_t>(ki[k])];
      if (fj < 0) continue;
      const int j = ki[k];  // K(row, j) is in column j
      same = same && ai[t] == fj;
      ai[t] = fj;
      av[t++] = kv[std::lower_bound(ki + ko[j], ki + ko[j + 1], row) - ki];
    }
  }
  return same;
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
    case LinearSolver::external:   // handled above
    case LinearSolver::multigrid:  // solve_static turns it into `external`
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
