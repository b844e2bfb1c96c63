#pragma once
// Internal to mss: restarted GMRES on a reduced tangent in compressed rows, shared by the
// static solver's inexact Newton (static_phases.cpp) and implicit dynamics (dynamics.cpp).
#include <Eigen/Core>
#include <cmath>

#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss::detail {

/// Right-preconditioned restarted GMRES: A x = b to |b - A x| <= tol |b|; returns iterations
/// (-1 if not converged in maxit). A is in rows: Eigen runs a row-major sparse times dense
/// product on all OpenMP threads, a column-major one on one. flexible: keeps the preconditioned
/// vectors (M may change between calls); otherwise x is updated by M applied once to the Krylov
/// combination, which halves the memory (restart + 1 vectors).
template <class Prec>
int gmres(const RowMajorMatrix& Ar, const Eigen::VectorXd& b, Prec&& M, double tol, int maxit,
          int restart, bool flexible, Eigen::VectorXd& x) {
  const Eigen::Index n = b.size();
  x = Eigen::VectorXd::Zero(n);
  const double bn = b.norm();
  if (bn == 0) return 0;
  int total = 0;
  Eigen::VectorXd r = b;
  while (total < maxit) {
    const double beta = r.norm();
    if (beta <= tol * bn) return total;
    Eigen::MatrixXd V(n, restart + 1), Z(flexible ? n : 0, flexible ? restart : 0);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(restart + 1, restart);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(restart + 1), cs(restart), sn(restart);
    V.col(0) = r / beta;
    g(0) = beta;
    int k = 0;
    for (; k < restart && total < maxit; ++k, ++total) {
      Eigen::VectorXd z = M(V.col(k).eval());
      Eigen::VectorXd w = Ar * z;
      if (flexible) Z.col(k) = z;
      for (int i = 0; i <= k; ++i) {  // modified Gram-Schmidt
        H(i, k) = w.dot(V.col(i));
        w -= H(i, k) * V.col(i);
      }
      H(k + 1, k) = w.norm();
      if (H(k + 1, k) > 0) V.col(k + 1) = w / H(k + 1, k);
      for (int i = 0; i < k; ++i) {  // apply the previous rotations
        const double t = cs(i) * H(i, k) + sn(i) * H(i + 1, k);
        H(i + 1, k) = -sn(i) * H(i, k) + cs(i) * H(i + 1, k);
        H(i, k) = t;
      }
      const double d = std::hypot(H(k, k), H(k + 1, k));
      cs(k) = H(k, k) / d;
      sn(k) = H(k + 1, k) / d;
      H(k, k) = d;
      H(k + 1, k) = 0;
      g(k + 1) = -sn(k) * g(k);
      g(k) = cs(k) * g(k);
      if (std::abs(g(k + 1)) <= tol * bn) {
        ++k;
        ++total;
        break;
      }
    }
    const Eigen::VectorXd y = H.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
    if (flexible)
      x += Z.leftCols(k) * y;
    else
      x += M((V.leftCols(k) * y).eval());
    r = b - Ar * x;
    if (r.norm() <= tol * bn) return total;
  }
  return -1;
}

}  // namespace mssfem::mss::detail
