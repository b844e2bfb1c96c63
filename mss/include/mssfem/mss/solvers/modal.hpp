#pragma once
// Natural vibration about the rest configuration: the generalised symmetric eigenproblem
//   K phi = omega^2 M phi   over the free DOFs,
// K the rest tangent (its symmetric part (K + K^T)/2 when the model's tangent is unsymmetric,
// as the `deformation` corrective rule's is), M the lumped masses or a consistent mass matrix.
// The lowest modes come from shift-invert Lanczos (Spectra's SymGEigsShiftSolver) on one
// CHOLMOD factorization of K - sigma M (UMFPACK if that is not positive definite); systems of
// at most `dense_max_dofs` free DOFs are solved densely (every mode, LAPACK-free Eigen).
#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

struct ModalOptions {
  int modes = 12;  ///< number of lowest modes wanted, >= 1 and <= the free DOFs
  /// sigma, (rad/s)^2: the modes nearest to it are found. NaN (default): -1e-6 tr(K)/tr(M),
  /// slightly negative, so that K - sigma M stays positive definite for a free body (rigid
  /// modes at omega = 0) and the modes come out lowest first.
  double shift = std::numeric_limits<double>::quiet_NaN();
  double tolerance = 1e-10;   ///< Spectra's relative tolerance on the Ritz values
  int max_iterations = 1000;  ///< Lanczos restarts; not converged after these: SolverError
  int lanczos_vectors = 0;    ///< ncv; 0: max(2 modes + 1, 30), at most the free DOFs
  int dense_max_dofs = 300;   ///< at most this many free DOFs: dense generalised solve
};

struct ModalResult {
  Eigen::VectorXd omega2;        ///< #modes eigenvalues omega^2, (rad/s)^2, ascending
  Eigen::VectorXd frequency_hz;  ///< #modes sqrt(max(omega^2, 0)) / (2 pi), Hz
  /// 3N by #modes mode shapes, M-orthonormal over the free DOFs (phi^T M phi = 1, kg^-1/2),
  /// zero at the fixed DOFs; each one's largest-magnitude entry is positive.
  Eigen::MatrixXd shapes;
  int free_dofs = 0;
  /// |K - K^T|_F / |K|_F of the reduced rest tangent before it is symmetrised (0 if symmetric).
  double antisymmetry = 0;
  double shift = 0;    ///< the sigma used, (rad/s)^2
  int iterations = 0;  ///< Lanczos restarts (0 for dense)
  std::string solver;  ///< "spectra-shift-invert/cholmod", ".../umfpack" or "eigen-dense"
};

/// The 3N by 3N diagonal mass matrix of nodal masses (#N, kg).
SparseMatrix lumped_mass_matrix(const Eigen::VectorXd& masses);

/// Lowest modes of K phi = omega^2 M phi with `fixed_dofs` removed (K, M 3N by 3N; K is
/// symmetrised). Throws InputError for mismatched sizes, a fixed DOF out of range, modes < 1 or
/// above the free DOFs, a free DOF without mass (M_ii <= 0) or non-finite entries, and
/// SolverError when K - sigma M is singular or Lanczos does not converge.
ModalResult modal_analysis(const SparseMatrix& K, const SparseMatrix& M,
                           const std::vector<int>& fixed_dofs, const ModalOptions& options = {});

/// The model's rest tangent with its lumped masses (or `mass`, 3N by 3N, e.g. a consistent
/// mass matrix); planar models add their z DOFs to `fixed_dofs`.
ModalResult modal_analysis(const ForceModel& model, const std::vector<int>& fixed_dofs,
                           const ModalOptions& options = {}, const SparseMatrix* mass = nullptr);

/// Modal assurance criterion (a.b)^2 / ((a.a)(b.b)) in [0, 1]; 0 if either vector is zero.
double modal_assurance(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace mssfem::mss
