#pragma once
// Dirichlet elimination (free/fixed DOF maps) and the sparse linear solves shared by the static
// and implicit dynamic solvers.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>
#include <vector>

#include "mssfem/mss/static_solver.hpp"  // IWYU pragma: keep

namespace mssfem::mss {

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
  /// K[free, free]. The reduced pattern and the value map of the last K's pattern are cached:
  /// a K with the same (compressed) pattern only copies values (no triplets).
  SparseMatrix extract_ff(const SparseMatrix& K) const;
  SparseMatrix extract_fd(const SparseMatrix& K) const;  ///< K[free, fixed]

 private:
  int n_;
  std::vector<int> fixed_, free_, map_;  // map_: dof -> free index or -(fixed index) - 1
  struct FFCache {
    std::vector<int> outer, inner;  // pattern of the K it was built for
    SparseMatrix A;                 // reduced pattern
    std::vector<long long> src;     // A.valuePtr()[t] = K.valuePtr()[src[t]]
  };
  mutable std::shared_ptr<FFCache> ff_cache_;
};

/// (A + A^T) / 2, exactly symmetric.
SparseMatrix symmetric_part(const SparseMatrix& A);

/// A linear solver supplied by the caller (e.g. an AMG-preconditioned Krylov method from a
/// library mss does not link): factor() gets the reduced matrix, solve() a right-hand side.
class ExternalLinearSolver {
 public:
  virtual ~ExternalLinearSolver() = default;
  virtual void factor(const SparseMatrix& A) = 0;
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
