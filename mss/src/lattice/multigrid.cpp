// Geometric multigrid V-cycle on a brick lattice (Galerkin coarse levels, Chebyshev-Jacobi
// smoothing, CHOLMOD or UMFPACK at the coarsest level, an hourglass-envelope branch on the finest).
#include "mssfem/mss/lattice/multigrid.hpp"

#include <omp.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Eigenvalues>
#include <Eigen/UmfPackSupport>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "lattice/multigrid_choice.hpp"
#include "lattice/node_lattice.hpp"

namespace mssfem::mss {
namespace {

/// The lattice of one level (node_lattice.hpp: plane coordinates per axis, the level's node at
/// each lattice point, -1: none) and each node's free DOF per component (-1: fixed).
struct Grid : NodeLattice {
  std::vector<int> dof;  // 3 node + c -> free DOF, or -1
  int num_dofs = 0;
};

Grid fine_grid(const Eigen::MatrixX3d& X, const std::vector<int>& fixed) {
  const int N = static_cast<int>(X.rows());
  Grid g;
  static_cast<NodeLattice&>(g) = node_lattice(X, "make_lattice_multigrid");
  g.dof.assign(static_cast<size_t>(3) * N, 0);
  for (int d : fixed) {
    if (d < 0 || d >= 3 * N)
      throw InputError("make_lattice_multigrid: fixed DOF " + std::to_string(d) +
                       " is outside [0, " + std::to_string(3 * N) + ")");
    g.dof[static_cast<size_t>(d)] = -1;
  }
  for (int& d : g.dof)
    if (d == 0)
      d = g.num_dofs++;
    else
      d = -1;
  return g;
}

/// Planes kept on a coarser level: every other one and the last (all of them from 2 planes).
std::vector<int> kept_planes(int n) {
  std::vector<int> s;
  for (int i = 0; i < n; ++i)
    if (n <= 2 || i % 2 == 0 || i == n - 1) s.push_back(i);
  return s;
}

/// The coarser grid (its nodes are fine nodes at kept lattice points) and the trilinear
/// prolongation P (fine free DOFs x coarse free DOFs), rows summing to 1 where no stencil
/// node is fixed or missing (missing ones: the weights are renormalised over the others).
Grid coarsen(const Grid& f, RowMajorMatrix& P) {
  Grid c;
  std::array<std::vector<int>, 3> keep, pos;
  for (int a = 0; a < 3; ++a) {
    const size_t A = static_cast<size_t>(a);
    keep[A] = kept_planes(f.n(a));
    pos[A].assign(static_cast<size_t>(f.n(a)), -1);
    for (size_t t = 0; t < keep[A].size(); ++t) {
      pos[A][static_cast<size_t>(keep[A][t])] = static_cast<int>(t);
      c.coord[A].push_back(f.coord[A][static_cast<size_t>(keep[A][t])]);
    }
  }
  c.node.assign(static_cast<size_t>(c.n(0)) * c.n(1) * c.n(2), -1);
  std::vector<int> fine_of;  // coarse node -> fine node
  for (int k = 0; k < c.n(2); ++k)
    for (int j = 0; j < c.n(1); ++j)
      for (int i = 0; i < c.n(0); ++i) {
        const int fn = f.node[static_cast<size_t>(f.point(keep[0][static_cast<size_t>(i)],
                                                          keep[1][static_cast<size_t>(j)],
                                                          keep[2][static_cast<size_t>(k)]))];
        if (fn < 0) continue;
        c.node[static_cast<size_t>(c.point(i, j, k))] = static_cast<int>(fine_of.size());
        fine_of.push_back(fn);
        c.index.push_back({i, j, k});
      }
  c.dof.assign(3 * fine_of.size(), -1);
  for (size_t n = 0; n < fine_of.size(); ++n)
    for (size_t a = 0; a < 3; ++a)
      if (f.dof[3 * static_cast<size_t>(fine_of[n]) + a] >= 0) c.dof[3 * n + a] = c.num_dofs++;

  // 1D stencils: a kept plane is itself; another lies between its two kept neighbours.
  const auto stencil = [&](int a, int i, std::array<std::pair<int, double>, 2>& s) {
    const size_t A = static_cast<size_t>(a);
    const int p = pos[A][static_cast<size_t>(i)];
    if (p >= 0) {
      s[0] = {p, 1.0};
      return 1;
    }
    const auto& x = f.coord[A];
    const double t = (x[static_cast<size_t>(i)] - x[static_cast<size_t>(i) - 1]) /
                     (x[static_cast<size_t>(i) + 1] - x[static_cast<size_t>(i) - 1]);
    s[0] = {pos[A][static_cast<size_t>(i) - 1], 1 - t};
    s[1] = {pos[A][static_cast<size_t>(i) + 1], t};
    return 2;
  };
  std::vector<int> outer(static_cast<size_t>(f.num_dofs) + 1, 0);
  std::vector<int> cols;
  std::vector<double> vals;
  const int nf = static_cast<int>(f.index.size());
  std::vector<std::pair<int, double>> row;
  for (int n = 0; n < nf; ++n) {
    std::array<std::array<std::pair<int, double>, 2>, 3> s;
    std::array<int, 3> m{};
    for (int a = 0; a < 3; ++a)
      m[static_cast<size_t>(a)] = stencil(
          a, f.index[static_cast<size_t>(n)][static_cast<size_t>(a)], s[static_cast<size_t>(a)]);
    for (int comp = 0; comp < 3; ++comp) {
      const int fd = f.dof[3 * static_cast<size_t>(n) + static_cast<size_t>(comp)];
      if (fd < 0) continue;
      row.clear();
      double present = 0;
      for (int z = 0; z < m[2]; ++z)
        for (int y = 0; y < m[1]; ++y)
          for (int x = 0; x < m[0]; ++x) {
            const int cn = c.node[static_cast<size_t>(c.point(s[0][static_cast<size_t>(x)].first,
                                                              s[1][static_cast<size_t>(y)].first,
                                                              s[2][static_cast<size_t>(z)].first))];
            if (cn < 0) continue;
            const double w = s[0][static_cast<size_t>(x)].second *
                             s[1][static_cast<size_t>(y)].second *
                             s[2][static_cast<size_t>(z)].second;
            present += w;
            const int cd = c.dof[3 * static_cast<size_t>(cn) + static_cast<size_t>(comp)];
            if (cd >= 0 && w != 0) row.emplace_back(cd, w);
          }
      std::sort(row.begin(), row.end());
      for (const auto& [cd, w] : row) {
        cols.push_back(cd);
        vals.push_back(w / present);
      }
      outer[static_cast<size_t>(fd) + 1] = static_cast<int>(cols.size());
    }
  }
  // Rows are written in free-DOF order (node-major, as the DOFs were numbered).
  P.resize(f.num_dofs, c.num_dofs);
  P.resizeNonZeros(static_cast<Eigen::Index>(cols.size()));
  std::copy(outer.begin(), outer.end(), P.outerIndexPtr());
  std::copy(cols.begin(), cols.end(), P.innerIndexPtr());
  std::copy(vals.begin(), vals.end(), P.valuePtr());
  return c;
}

/// C = A B on all OpenMP threads (rows in contiguous blocks); each entry sums A's row in stored
/// order, so the product does not depend on the thread count. Columns sorted. The pattern is
/// counted first and C allocated once. same_pattern: C already holds a product of matrices with
/// A's and B's patterns; only its values are recomputed, in place and in the same order.
void multiply_into(const RowMajorMatrix& A, const RowMajorMatrix& B, RowMajorMatrix& C,
                   bool same_pattern) {
  const int m = static_cast<int>(A.rows());
  const int n = static_cast<int>(B.cols());
  const int nt = omp_get_max_threads();
  const bool par = A.nonZeros() > 20000;
  if (!same_pattern) {
    std::vector<int> outer(static_cast<size_t>(m) + 1, 0);
#pragma omp parallel num_threads(nt) if (par)
    {
      std::vector<int> mark(static_cast<size_t>(n), -1);
#pragma omp for schedule(static)
      for (int r = 0; r < m; ++r) {
        int count = 0;
        for (RowMajorMatrix::InnerIterator ia(A, r); ia; ++ia)
          for (RowMajorMatrix::InnerIterator ib(B, ia.index()); ib; ++ib) {
            int& mk = mark[static_cast<size_t>(ib.index())];
            if (mk != r) {
              mk = r;
              ++count;
            }
          }
        outer[static_cast<size_t>(r) + 1] = count;
      }
    }
    for (int r = 0; r < m; ++r) outer[static_cast<size_t>(r) + 1] += outer[static_cast<size_t>(r)];
    RowMajorMatrix(m, n).swap(C);
    C.resizeNonZeros(outer.back());
    std::copy(outer.begin(), outer.end(), C.outerIndexPtr());
  }
  const int* co = C.outerIndexPtr();
  int* ci = C.innerIndexPtr();
  double* cv = C.valuePtr();
#pragma omp parallel num_threads(nt) if (par)
  {
    std::vector<double> acc(static_cast<size_t>(n), 0.0);
    std::vector<int> mark(static_cast<size_t>(n), -1);
#pragma omp for schedule(static)
    for (int r = 0; r < m; ++r) {
      int* cols = ci + co[r];
      int k = 0;
      for (RowMajorMatrix::InnerIterator ia(A, r); ia; ++ia)
        for (RowMajorMatrix::InnerIterator ib(B, ia.index()); ib; ++ib) {
          const size_t j = static_cast<size_t>(ib.index());
          if (mark[j] != r) {
            mark[j] = r;
            acc[j] = 0;
            if (!same_pattern) cols[k++] = ib.index();
          }
          acc[j] += ia.value() * ib.value();
        }
      const int len = co[r + 1] - co[r];
      if (!same_pattern) std::sort(cols, cols + len);
      for (int t = 0; t < len; ++t) cv[co[r] + t] = acc[static_cast<size_t>(cols[t])];
    }
  }
}

/// 64-bit FNV-1a hash of a compressed matrix's pattern (size, outer and inner indices).
unsigned long long pattern_fingerprint(const RowMajorMatrix& A) {
  unsigned long long h = 1469598103934665603ULL;
  const auto mix = [&h](long long v) {
    h ^= static_cast<unsigned long long>(v);
    h *= 1099511628211ULL;
  };
  mix(A.rows());
  mix(A.cols());
  mix(A.nonZeros());
  for (Eigen::Index i = 0; i <= A.outerSize(); ++i) mix(A.outerIndexPtr()[i]);
  for (Eigen::Index k = 0; k < A.nonZeros(); ++k) mix(A.innerIndexPtr()[k]);
  return h;
}

class LatticeMultigrid final : public ExternalLinearSolver {
 public:
  LatticeMultigrid(const Eigen::MatrixX3d& X, const std::vector<int>& fixed,
                   const MultigridOptions& opt)
      : opt_(opt) {
    if (opt.smoother_degree < 1 || opt.eigen_iterations < 1 || opt.coarse_max_dofs < 1 ||
        !(opt.smoother_range > 1) || !(opt.coarse_sqrt_factor >= 0))
      throw InputError(
          "make_lattice_multigrid: smoother_degree, eigen_iterations and coarse_max_dofs must be "
          ">= 1, smoother_range > 1 and coarse_sqrt_factor >= 0");
    Grid g = fine_grid(X, fixed);
    num_dofs_ = g.num_dofs;
    const double coarse_max =
        std::max(static_cast<double>(opt.coarse_max_dofs),
                 opt.coarse_sqrt_factor * std::sqrt(static_cast<double>(g.num_dofs)));
    // Prolongations per depth while the level is too big for the direct solve and coarsens.
    while (g.num_dofs > coarse_max) {
      RowMajorMatrix P;
      Grid c = coarsen(g, P);
      if (c.num_dofs >= g.num_dofs || c.num_dofs == 0) break;
      if (P_.empty() && opt.hourglass_branch) hourglass_ = hourglass_prolongation(g, P);
      P_.push_back(P);
      R_.emplace_back(P.transpose());
      g = std::move(c);
    }
    // Levels: the trilinear chain, then (if any) the hourglass chain from depth 1 down.
    const int depths = static_cast<int>(P_.size()) + 1;
    for (int d = 0; d < depths; ++d) add_level(d, d + 1 < depths ? d + 1 : -1);
    if (depths > 1 && opt.hourglass_branch) {
      const int first = static_cast<int>(levels_.size());
      for (int d = 1; d < depths; ++d)
        add_level(d, d + 1 < depths ? static_cast<int>(levels_.size()) + 1 : -1);
      levels_[0].children.push_back({&hourglass_.first, &hourglass_.second, first});
    }
  }

  std::string name() const override { return "lattice-mg"; }
  bool preconditions_unsymmetric() const override { return opt_.unsymmetric; }
  bool is_linear() const override { return true; }
  int last_iterations() const override { return 1; }  // one V-cycle per solve()

  void factor(const SparseMatrix& A) override {
    check_size(A.rows(), A.cols());
    unsymmetric_ = false;
    fine_.reset();
    RowMajorMatrix& F = levels_[0].A;
    if (A.isCompressed()) {  // symmetric: its columns are its rows (no transposing conversion)
      F.resize(A.rows(), A.cols());
      F.resizeNonZeros(A.nonZeros());
      std::copy(A.outerIndexPtr(), A.outerIndexPtr() + A.outerSize() + 1, F.outerIndexPtr());
      std::copy(A.innerIndexPtr(), A.innerIndexPtr() + A.nonZeros(), F.innerIndexPtr());
      std::copy(A.valuePtr(), A.valuePtr() + A.nonZeros(), F.valuePtr());
    } else {
      RowMajorMatrix T(A);
      F.swap(T);
    }
    build_levels();
  }

  /// Keeps A (no copy): the finest smoother reads A's values as they are at each solve.
  void factor_unsymmetric(std::shared_ptr<const RowMajorMatrix> A) override {
    if (!opt_.unsymmetric) {
      factor_symmetric_part(std::move(A));
      return;
    }
    check_size(A->rows(), A->cols());
    unsymmetric_ = true;
    RowMajorMatrix().swap(levels_[0].A);
    fine_ = std::move(A);
    build_levels();
  }

  Eigen::VectorXd solve(const Eigen::VectorXd& b) override {
    Eigen::VectorXd x(b.size());
    cycle(0, b, x);
    return x;
  }

 private:
  void check_size(Eigen::Index rows, Eigen::Index cols) const {
    if (rows != num_dofs_ || cols != num_dofs_)
      throw InputError("lattice multigrid: matrix is " + std::to_string(rows) + " x " +
                       std::to_string(cols) + ", expected " + std::to_string(num_dofs_) +
                       " free DOFs");
  }

  /// The finest operator: the kept matrix of factor_unsymmetric, else levels_[0].A.
  const RowMajorMatrix& op(size_t l) const { return l == 0 && fine_ ? *fine_ : levels_[l].A; }

  /// The Galerkin levels below the finest operator, their smoothers and the coarsest factor.
  /// A finest pattern seen at the last call keeps every level's pattern (values recomputed).
  void build_levels() {
    const unsigned long long fp = pattern_fingerprint(op(0));
    const bool same = built_ && fp == fine_pattern_;
    built_ = false;  // until the levels are complete (a throw leaves them partial)
    for (size_t l = 0; l < levels_.size(); ++l) {
      Level& L = levels_[l];
      L.ap.resize(L.children.size());
      for (size_t c = 0; c < L.children.size(); ++c) {
        const Child& ch = L.children[c];
        multiply_into(op(l), *ch.P, L.ap[c], same);
        multiply_into(*ch.R, L.ap[c], levels_[static_cast<size_t>(ch.level)].A, same);
      }
      prepare(L, static_cast<int>(l));
    }
    fine_pattern_ = fp;
    built_ = true;
  }

  struct Child {
    const RowMajorMatrix* P;  // to the parent from the child
    const RowMajorMatrix* R;  // P^T
    int level;
  };
  struct Level {
    RowMajorMatrix A;
    std::vector<Child> children;
    std::vector<RowMajorMatrix> ap;  // A P of each child (kept: its pattern is reused)
    Eigen::VectorXd dinv;            // 1 / diag(A)
    double lmax = 0;                 // of D^-1 A, boosted
    std::unique_ptr<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>> direct;
    std::unique_ptr<Eigen::UmfPackLU<SparseMatrix>> lu;  // the coarsest, unsymmetric
    SparseMatrix lu_matrix;      // UmfPackLU keeps pointers into it and passes them to solves
    Eigen::VectorXd f, x, r, d;  // work vectors of a cycle
  };

  /// P_h = S P: row (node n, component c) of P times s_c(n) = (-1)^(sum of n's other two
  /// lattice indices).
  static std::pair<RowMajorMatrix, RowMajorMatrix> hourglass_prolongation(const Grid& g,
                                                                          const RowMajorMatrix& P) {
    RowMajorMatrix Ph = P;
    for (size_t n = 0; n < g.index.size(); ++n)
      for (size_t c = 0; c < 3; ++c) {
        const int fd = g.dof[3 * n + c];
        if (fd < 0) continue;
        const auto& q = g.index[n];
        if (((q[(c + 1) % 3] + q[(c + 2) % 3]) & 1) == 0) continue;
        for (RowMajorMatrix::InnerIterator it(Ph, fd); it; ++it) it.valueRef() = -it.value();
      }
    RowMajorMatrix Rh(Ph.transpose());
    return {std::move(Ph), std::move(Rh)};
  }

  /// A level at `depth` (its prolongation P_[depth]) whose trilinear child is level `child`
  /// (-1: the coarsest, factored).
  void add_level(int depth, int child) {
    Level L;
    if (child >= 0) {
      const size_t d = static_cast<size_t>(depth);
      L.children.push_back({&P_[d], &R_[d], child});
    }
    levels_.push_back(std::move(L));
  }

  void prepare(Level& L, int l) {
    const RowMajorMatrix& A = op(static_cast<size_t>(l));
    const Eigen::Index n = A.rows();
    L.f.resize(n);
    L.x.resize(n);
    L.r.resize(n);
    L.d.resize(n);
    L.direct.reset();
    L.lu.reset();
    if (L.children.empty() && unsymmetric_) {
      L.lu_matrix = SparseMatrix(A);
      L.lu = std::make_unique<Eigen::UmfPackLU<SparseMatrix>>();
      L.lu->umfpackControl()(UMFPACK_IRSTEP) = 0;  // a preconditioner: no iterative refinement
      L.lu->compute(L.lu_matrix);
      if (L.lu->info() != Eigen::Success)
        throw SolverError("lattice multigrid: the coarsest operator (level " + std::to_string(l) +
                          ", " + std::to_string(n) + " DOFs) is singular");
      return;
    }
    if (L.children.empty()) {
      SparseMatrix Ac(A);
      L.direct = std::make_unique<Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower>>();
      L.direct->compute(Ac);
      if (L.direct->info() != Eigen::Success)
        throw SolverError("lattice multigrid: the coarsest operator (level " + std::to_string(l) +
                          ", " + std::to_string(n) + " DOFs) is not positive definite");
      return;
    }
    L.dinv = A.diagonal();
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!(L.dinv(i) > 0))
        throw SolverError("lattice multigrid: level " + std::to_string(l) + " has diagonal " +
                          std::to_string(L.dinv(i)) + " at DOF " + std::to_string(i) +
                          " (not positive definite)");
      L.dinv(i) = 1 / L.dinv(i);
    }
    // lambda_max of D^-1 A (similar to B = D^-1/2 A D^-1/2) by Lanczos on B from a fixed
    // pseudo-random start: the largest Ritz value, from below, boosted by 1.1. (On an
    // unsymmetric A the same recurrence, its tridiagonal symmetric by construction, estimates.)
    Eigen::VectorXd sq = L.dinv.cwiseSqrt();
    Eigen::VectorXd& v = L.x;
    Eigen::VectorXd& w = L.r;
    Eigen::VectorXd& vold = L.d;
    unsigned long long seed = 0x9E3779B97F4A7C15ULL;
    for (Eigen::Index i = 0; i < n; ++i) {
      seed = seed * 6364136223846793005ULL + 1442695040888963407ULL;
      v(i) = static_cast<double>(seed >> 11) * 0x1.0p-53 - 0.5;
    }
    v.normalize();
    vold.setZero();
    const int k = std::min<int>(opt_.eigen_iterations, static_cast<int>(n));
    std::vector<double> alpha, beta;
    double b_prev = 0;
    for (int it = 0; it < k; ++it) {
      w.noalias() = A * sq.cwiseProduct(v);
      w = sq.cwiseProduct(w) - b_prev * vold;
      const double a = w.dot(v);
      w -= a * v;
      const double b = w.norm();
      alpha.push_back(a);
      if (!std::isfinite(a) || !std::isfinite(b))
        throw SolverError("lattice multigrid: level " + std::to_string(l) +
                          " eigenvalue estimate is not finite");
      if (b <= 1e-12 * std::abs(a) || it + 1 == k) break;
      beta.push_back(b);
      vold = v;
      v = w / b;
      b_prev = b;
    }
    const int m = static_cast<int>(alpha.size());
    Eigen::MatrixXd T = Eigen::MatrixXd::Zero(m, m);
    for (int i = 0; i < m; ++i) {
      T(i, i) = alpha[static_cast<size_t>(i)];
      if (i + 1 < m) T(i, i + 1) = T(i + 1, i) = beta[static_cast<size_t>(i)];
    }
    const double lambda =
        Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(T).eigenvalues().maxCoeff();
    if (!(lambda > 0))
      throw SolverError("lattice multigrid: level " + std::to_string(l) +
                        " has largest eigenvalue estimate " + std::to_string(lambda) +
                        " (not positive definite)");
    L.lmax = 1.1 * lambda;
  }

  /// Chebyshev iteration for A x = f on [lmax / range, lmax] of D^-1 A (Saad, Iterative
  /// Methods, Algorithm 12.1), from x = 0 or the given x; leaves r = f - A x.
  void smooth(Level& L, const RowMajorMatrix& A, const Eigen::VectorXd& f, Eigen::VectorXd& x,
              bool zero_start) const {
    const double hi = L.lmax, lo = hi / opt_.smoother_range;
    const double theta = 0.5 * (hi + lo), delta = 0.5 * (hi - lo), sigma = theta / delta;
    double rho = 1 / sigma;
    Eigen::VectorXd& r = L.r;
    Eigen::VectorXd& d = L.d;
    if (zero_start) {
      x.setZero();
      r = f;
    } else {
      r.noalias() = A * x;
      r = f - r;
    }
    d = L.dinv.cwiseProduct(r) / theta;
    for (int k = 1;; ++k) {
      x += d;
      r.noalias() -= A * d;
      if (k == opt_.smoother_degree) break;
      const double rho1 = 1 / (2 * sigma - rho);
      d = (rho1 * rho) * d + (2 * rho1 / delta) * L.dinv.cwiseProduct(r);
      rho = rho1;
    }
  }

  void cycle(int l, const Eigen::VectorXd& f, Eigen::VectorXd& x) {
    Level& L = levels_[static_cast<size_t>(l)];
    if (L.direct) {
      x = L.direct->solve(f);
      return;
    }
    if (L.lu) {
      x = L.lu->solve(f);
      return;
    }
    const RowMajorMatrix& A = op(static_cast<size_t>(l));
    smooth(L, A, f, x, true);
    for (size_t c = 0; c < L.children.size(); ++c) {
      const Child& ch = L.children[c];
      Level& C = levels_[static_cast<size_t>(ch.level)];
      C.f.noalias() = *ch.R * L.r;
      cycle(ch.level, C.f, C.x);
      x.noalias() += *ch.P * C.x;
      if (c + 1 < L.children.size()) {
        L.r.noalias() = A * x;
        L.r = f - L.r;
      }
    }
    smooth(L, A, f, x, false);
  }

  MultigridOptions opt_;
  bool unsymmetric_ = false;  // the levels hold an unsymmetric matrix (factor_unsymmetric)
  std::shared_ptr<const RowMajorMatrix> fine_;  // factor_unsymmetric's matrix
  bool built_ = false;                          // the levels are complete
  unsigned long long fine_pattern_ = 0;         // pattern_fingerprint of their finest operator
  int num_dofs_ = 0;
  std::vector<RowMajorMatrix> P_, R_;                    // depth d + 1 -> d, and its transpose
  std::pair<RowMajorMatrix, RowMajorMatrix> hourglass_;  // S P_[0] and its transpose
  std::vector<Level> levels_;
};

}  // namespace

std::shared_ptr<ExternalLinearSolver> make_lattice_multigrid(const Eigen::MatrixX3d& rest_nodes,
                                                             const std::vector<int>& fixed_dofs,
                                                             const MultigridOptions& opt) {
  return std::make_shared<LatticeMultigrid>(rest_nodes, fixed_dofs, opt);
}

namespace detail {

std::shared_ptr<ExternalLinearSolver> choose_lattice_multigrid(const ForceModel& model,
                                                               const std::vector<int>& fixed,
                                                               LinearSolver linear,
                                                               int min_free_dofs,
                                                               const MultigridOptions& opt) {
  const bool required = linear == LinearSolver::multigrid;
  const int free = model.num_dofs() - static_cast<int>(fixed.size());
  if (!required && (linear != LinearSolver::automatic || min_free_dofs <= 0 || model.planar() ||
                    model.symmetric_tangent() || free < min_free_dofs))
    return nullptr;
  try {
    return make_lattice_multigrid(unflatten(model.rest_positions()), fixed, opt);
  } catch (const InputError&) {
    if (required) throw;
    return nullptr;  // not a brick lattice: the other `automatic` choices
  }
}

}  // namespace detail

}  // namespace mssfem::mss
