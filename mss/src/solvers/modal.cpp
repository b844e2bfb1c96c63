// Lowest natural modes by shift-invert Lanczos (Spectra) on a sparse factorization, or densely.
#include "mssfem/mss/solvers/modal.hpp"

#include <Spectra/MatOp/SparseSymMatProd.h>
#include <Spectra/SymGEigsShiftSolver.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modes.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss {
namespace {

// Spectra's OpType for the shift-invert mode: y = (K - sigma M)^{-1} x by one factorization.
class ShiftSolve {
 public:
  using Scalar = double;
  ShiftSolve(const SparseMatrix& K, const SparseMatrix& M)
      : K_(K), M_(M), solve_(LinearSolver::cholmod, StaticOptions{}, false) {}
  Eigen::Index rows() const { return K_.rows(); }
  Eigen::Index cols() const { return K_.cols(); }
  void set_shift(double sigma) {
    SparseMatrix A = K_ - sigma * M_;
    solve_.factor(A, "modal_analysis: K - sigma M");
  }
  void perform_op(const double* x_in, double* y_out) const {
    const Eigen::Map<const Eigen::VectorXd> x(x_in, K_.rows());
    Eigen::Map<Eigen::VectorXd>(y_out, K_.rows()) = solve_.solve(x, "modal_analysis");
  }
  std::string name() const { return solve_.name(); }

 private:
  const SparseMatrix& K_;
  const SparseMatrix& M_;
  mutable LinearSolve solve_;
};

void check_finite(const SparseMatrix& A, const char* what) {
  for (Eigen::Index i = 0; i < A.nonZeros(); ++i)
    if (!std::isfinite(A.valuePtr()[i]))
      throw InputError(std::string("modal_analysis: ") + what + " has a non-finite entry");
}

// Sign convention and M-normalisation of each column over the free DOFs.
void normalise(Eigen::MatrixXd& phi, const SparseMatrix& M) {
  for (Eigen::Index j = 0; j < phi.cols(); ++j) {
    const double m = phi.col(j).dot(M * phi.col(j));
    if (m > 0) phi.col(j) /= std::sqrt(m);
    Eigen::Index imax = 0;
    phi.col(j).cwiseAbs().maxCoeff(&imax);
    if (phi(imax, j) < 0) phi.col(j) *= -1;
  }
}

}  // namespace

SparseMatrix lumped_mass_matrix(const Eigen::VectorXd& masses) {
  SparseMatrix M(3 * masses.size(), 3 * masses.size());
  M.reserve(Eigen::VectorXi::Constant(M.cols(), 1));
  for (Eigen::Index n = 0; n < masses.size(); ++n)
    for (int r = 0; r < 3; ++r) M.insert(3 * n + r, 3 * n + r) = masses(n);
  M.makeCompressed();
  return M;
}

double modal_assurance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const double aa = a.squaredNorm(), bb = b.squaredNorm();
  if (aa == 0 || bb == 0) return 0;
  const double ab = a.dot(b);
  return std::min(1.0, ab * ab / (aa * bb));
}

ModalResult modal_analysis(const SparseMatrix& K_full, const SparseMatrix& M_full,
                           const std::vector<int>& fixed_dofs, const ModalOptions& o) {
  const Eigen::Index n = K_full.rows();
  if (K_full.cols() != n || M_full.rows() != n || M_full.cols() != n)
    throw InputError("modal_analysis: K is " + std::to_string(K_full.rows()) + "x" +
                     std::to_string(K_full.cols()) + " and M " + std::to_string(M_full.rows()) +
                     "x" + std::to_string(M_full.cols()) + "; both must be square and equal");
  for (int d : fixed_dofs)
    if (d < 0 || d >= n)
      throw InputError("modal_analysis: fixed DOF " + std::to_string(d) + " outside [0, " +
                       std::to_string(n) + ")");
  check_finite(K_full, "the stiffness K");
  check_finite(M_full, "the mass matrix M");
  std::vector<int> fixed = fixed_dofs;
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  const ReducedSystem red(static_cast<int>(n), fixed);
  const int nf = red.num_free();
  if (o.modes < 1 || o.modes > nf)
    throw InputError("modal_analysis: " + std::to_string(o.modes) +
                     " modes requested, but the model has " + std::to_string(nf) +
                     " free DOFs (modes must be in [1, free DOFs])");
  SparseMatrix K = red.extract_ff(K_full), M = red.extract_ff(M_full);
  for (int i = 0; i < nf; ++i)
    if (!(M.coeff(i, i) > 0))
      throw InputError("modal_analysis: free DOF " + std::to_string(red.free_dofs()[i]) +
                       " has mass " + std::to_string(M.coeff(i, i)) + " (must be > 0)");

  ModalResult r;
  r.free_dofs = nf;
  const double knorm = K.norm();
  const SparseMatrix Kt = K.transpose();
  r.antisymmetry = knorm > 0 ? (K - Kt).norm() / knorm : 0;
  K = SparseMatrix(0.5 * (K + Kt));
  const SparseMatrix Ms = SparseMatrix(0.5 * (M + SparseMatrix(M.transpose())));
  r.shift = std::isnan(o.shift) ? -1e-6 * K.diagonal().sum() / Ms.diagonal().sum() : o.shift;

  Eigen::VectorXd lambda;
  Eigen::MatrixXd phi;
  if (nf <= o.dense_max_dofs) {
    const Eigen::MatrixXd Kd = K, Md = Ms;
    Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> es(Kd, Md);
    if (es.info() != Eigen::Success)
      throw SolverError("modal_analysis: the dense generalised eigensolver failed");
    lambda = es.eigenvalues().head(o.modes);  // ascending
    phi = es.eigenvectors().leftCols(o.modes);
    r.solver = "eigen-dense";
  } else {
    ShiftSolve op(K, Ms);
    Spectra::SparseSymMatProd<double> bop(Ms);
    const int ncv = std::min(nf, std::max(2 * o.modes + 1, std::max(30, o.lanczos_vectors)));
    Spectra::SymGEigsShiftSolver<ShiftSolve, Spectra::SparseSymMatProd<double>,
                                 Spectra::GEigsMode::ShiftInvert>
        solver(op, bop, o.modes, o.lanczos_vectors > 0 ? std::min(nf, o.lanczos_vectors) : ncv,
               r.shift);
    solver.init();
    solver.compute(Spectra::SortRule::LargestMagn, o.max_iterations, o.tolerance,
                   Spectra::SortRule::SmallestAlge);
    if (solver.info() != Spectra::CompInfo::Successful)
      throw SolverError("modal_analysis: shift-invert Lanczos did not converge for " +
                        std::to_string(o.modes) + " modes in " + std::to_string(o.max_iterations) +
                        " restarts (tolerance " + std::to_string(o.tolerance) + ")");
    lambda = solver.eigenvalues();
    phi = solver.eigenvectors();
    r.iterations = static_cast<int>(solver.num_iterations());
    r.solver = "spectra-shift-invert/" + op.name();
  }
  if (!lambda.allFinite() || !phi.allFinite())
    throw SolverError("modal_analysis: the eigensolver returned non-finite values");
  normalise(phi, Ms);
  r.omega2 = lambda;
  r.frequency_hz = lambda.unaryExpr(
      [](double l) { return std::sqrt(std::max(l, 0.0)) / (2 * std::numbers::pi); });
  r.shapes = Eigen::MatrixXd::Zero(n, o.modes);
  for (int j = 0; j < o.modes; ++j) r.shapes.col(j) = red.scatter(phi.col(j));
  return r;
}

ModalResult modal_analysis(const ForceModel& model, const std::vector<int>& fixed_dofs,
                           const ModalOptions& options, const SparseMatrix* mass) {
  const SparseMatrix K = model.tangent(model.rest_positions());
  const SparseMatrix M = mass ? *mass : lumped_mass_matrix(model.masses());
  return modal_analysis(K, M, with_planar_dofs(model, fixed_dofs), options);
}

}  // namespace mssfem::mss
