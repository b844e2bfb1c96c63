#pragma once
// Dirichlet elimination (free/fixed DOF maps) and the sparse linear solves shared by the static
// and implicit dynamic solvers.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/mss/solvers/static_solver.hpp"  // IWYU pragma: keep

namespace mssfem::mss {

using RowMajorMatrix = Eigen::SparseMatrix<double, Eigen::RowMajor>;

/// Splits n DOFs into free and fixed ones (fixed sorted as given).
class ReducedSystem {
 public:
  ReducedSystem(int n, std::vector<int> fixed);
  int num_free() const { return static_cast<int>(free_.size()); }
  const std::vector<int>& free_dofs() const { return free_; }
  const std::vector<int>& fixed_dofs() const { return fixed_; }
  Eigen::VectorXd gather(const Eigen::VectorXd& v) const;        ///< free entries
  Eigen::VectorXd gather_fixed(const Eigen::VectorXd& v) const;  ///< fixed entries
  Eigen::VectorXd scatter(const Eigen::VectorXd& vf) const;      ///< free -> full, 0 elsewhere
  /// K[free, free]. The reduced pattern and the value map of the last K's pattern are cached
  /// (recognised by its nonzero count and a 64-bit hash of its indices, not a copy of them: at
  /// 1e6 bricks a copy is 1 GB): a K with the same (compressed) pattern only copies values.
  SparseMatrix extract_ff(const SparseMatrix& K) const;
  /// K[free, free] in compressed rows, built straight from K's columns (no column-major copy
  /// and conversion: two matrices instead of three at the peak). K must be compressed and
  /// structurally symmetric, as every tangent here is; otherwise the row-major copy of
  /// extract_ff(K). Cached like extract_ff.
  RowMajorMatrix extract_ff_rows(const SparseMatrix& K) const;
  /// extract_ff_rows(K) into A: when A already has the reduced pattern of K's (cached)
  /// pattern, only its values are overwritten (no second matrix) and true is returned;
  /// otherwise A is replaced and false is returned.
  bool extract_ff_rows_into(const SparseMatrix& K, RowMajorMatrix& A) const;
  SparseMatrix extract_fd(const SparseMatrix& K) const;  ///< K[free, fixed]

 private:
  int n_;
  std::vector<int> fixed_, free_, map_;  // map_: dof -> free index or -(fixed index) - 1
  struct FFCache {
    long long nnz = 0;                   // the K it was built for: nonzeros and
    unsigned long long fingerprint = 0;  // a 64-bit FNV-1a hash of its outer and inner indices
    std::vector<int> outer, inner;       // reduced pattern (compressed columns)
    std::vector<int> src;                // A.valuePtr()[t] = K.valuePtr()[src[t]]
  };
  mutable std::shared_ptr<FFCache> ff_cache_;
  struct FFRowCache {
    long long nnz = 0;
    unsigned long long fingerprint = 0;
    std::vector<int> outer;  // reduced row starts; the row's columns are K's column, filtered
    std::vector<int> cols;   // reduced column of each entry (the rows' pattern)
    // A.valuePtr()[t] = K.valuePtr()[src[t]]; empty (and cols too) above kMaxRowSlots
    // nonzeros of K, where each extraction finds K(row, j) by binary search in column j.
    std::vector<int> src;
    bool symmetric_pattern = true;
  };
  mutable std::shared_ptr<FFRowCache> ff_row_cache_;
  /// The row pattern of K[free, free] (compressed K of size n) for extract_ff_rows_into.
  std::shared_ptr<FFRowCache> ff_row_pattern(const SparseMatrix& K,
                                             unsigned long long fingerprint) const;
};

/// (A + A^T) / 2, exactly symmetric. A structurally symmetric compressed A is averaged in
/// place on one copy (no transpose and sum).
SparseMatrix symmetric_part(const SparseMatrix& A);
/// The same from compressed rows (a symmetric matrix's rows are its columns).
SparseMatrix symmetric_part(const RowMajorMatrix& A);

/// A linear solver supplied by the caller (e.g. an AMG-preconditioned Krylov method from a
/// library mss does not link): factor() gets the reduced matrix, solve() a right-hand side.
class ExternalLinearSolver {
 public:
  virtual ~ExternalLinearSolver() = default;
  virtual void factor(const SparseMatrix& A) = 0;  ///< A symmetric
  /// factor() of (A + A^T) / 2 for a compressed, structurally symmetric A that the caller
  /// keeps. An implementation may keep the pointer and read A's symmetric part on the fly
  /// instead of storing it (one matrix less at the peak); the caller may then overwrite A's
  /// values in place (same pattern) between solves, and solve() uses the new values where it
  /// reads A (e.g. a multigrid fine-level smoother) and the factored ones elsewhere. Default:
  /// factor(symmetric_part(*A)).
  virtual void factor_symmetric_part(std::shared_ptr<const RowMajorMatrix> A) {
    factor(symmetric_part(*A));
  }
  /// The preconditioner of an unsymmetric tangent A (compressed rows, kept by the caller as
  /// for factor_symmetric_part): the solvers that can build one from A itself override it (the
  /// lattice multigrid with MultigridOptions::unsymmetric); default factor_symmetric_part(A).
  virtual void factor_unsymmetric(std::shared_ptr<const RowMajorMatrix> A) {
    factor_symmetric_part(std::move(A));
  }
  /// True if factor_unsymmetric builds from A itself (not from its symmetric part).
  virtual bool preconditions_unsymmetric() const { return false; }
  virtual Eigen::VectorXd solve(const Eigen::VectorXd& b) = 0;
  virtual std::string name() const = 0;
  virtual int last_iterations() const { return 0; }
  /// True if solve() is a fixed linear map between factor() calls (a factorization, a
  /// multigrid cycle); false for an inner iterative solve to a tolerance (flexible GMRES).
  virtual bool is_linear() const { return false; }
};

/// Factor-then-solve wrapper: CHOLMOD supernodal / UMFPACK with the pattern analysed once, CG /
/// BiCGSTAB, or a dense truncated pseudo-inverse (minimum-norm steps for singular systems).
class LinearSolve {
 public:
  LinearSolve(LinearSolver kind, const StaticOptions& opt, bool pseudo_inverse);
  ~LinearSolve();
  LinearSolve(const LinearSolve&) = delete;
  LinearSolve& operator=(const LinearSolve&) = delete;
  /// `where` names the step/iteration in error messages.
  void factor(const SparseMatrix& A, const std::string& where);
  Eigen::VectorXd solve(const Eigen::VectorXd& b, const std::string& where);
  std::string name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// True if |A - A^T|_max <= rel |A|_max.
bool numerically_symmetric(const SparseMatrix& A, double rel = 1e-12);

}  // namespace mssfem::mss
