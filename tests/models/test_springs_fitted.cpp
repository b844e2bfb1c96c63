// springs-fitted: the NNLS solver and the spring fit to the incompatible-mode brick.
#include <gtest/gtest.h>

#include <Eigen/QR>
#include <random>

#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/springs_fitted.hpp"

using namespace mssfem;
using namespace mssfem::models;

namespace {

BrickNodes box(double a, double b, double c) {
  return mssfem::mesh::trilinear::box_corners(Eigen::Vector3d(a, b, c));
}

// The fitted springs' homogeneous stiffness C (Voigt 6x6, engineering shear), from
// W = 1/2 u^T K u = V/2 e^T C e for u = eps X.
Eigen::Matrix<double, 6, 6> homogeneous_stiffness(const BrickNodes& X, const SpringFit& fit) {
  const Eigen::Matrix<double, 24, 24> K = pair_spring_stiffness(X, fit.k);
  const int ij[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {2, 0}};
  Eigen::Matrix<double, 24, 6> U;
  for (int m = 0; m < 6; ++m) {
    Eigen::Matrix3d eps = Eigen::Matrix3d::Zero();
    eps(ij[m][0], ij[m][1]) = eps(ij[m][1], ij[m][0]) = m < 3 ? 1.0 : 0.5;  // engineering shear 1
    for (int a = 0; a < 8; ++a) U.block<3, 1>(3 * a, m) = eps * X.row(a).transpose();
  }
  const double V = (X.row(7) - X.row(0)).prod();
  return U.transpose() * K * U / V;
}

}  // namespace

TEST(Nnls, RecoversANonnegativeSolutionAndMeetsKuhnTucker) {
  std::mt19937 gen(3);
  std::normal_distribution<double> g;
  Eigen::MatrixXd A(40, 12);
  for (Eigen::Index i = 0; i < A.size(); ++i) A.data()[i] = g(gen);
  Eigen::VectorXd x_true = Eigen::VectorXd::Zero(12);
  x_true << 1, 0, 2, 0, 0.5, 3, 0, 0, 1.5, 0, 0.25, 0;
  // Consistent data: the unique minimiser (A has full column rank) is x_true itself.
  EXPECT_LT((nnls(A, A * x_true) - x_true).norm(), 1e-12 * x_true.norm());
  // Data whose unconstrained minimiser has negative entries: Kuhn-Tucker conditions.
  Eigen::VectorXd b(40);
  for (Eigen::Index i = 0; i < b.size(); ++i) b(i) = g(gen);
  const Eigen::VectorXd x = nnls(A, b);
  EXPECT_LT(A.colPivHouseholderQr().solve(b).minCoeff(), 0.0);  // the constraint is active
  const Eigen::VectorXd w = A.transpose() * (b - A * x);
  const double scale = A.norm() * b.norm();
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    EXPECT_GE(x(j), 0.0);
    EXPECT_LT(w(j), 1e-10 * scale) << j;                       // no descent direction left
    if (x(j) > 0) {
      EXPECT_LT(std::abs(w(j)), 1e-10 * scale) << j;  // stationary on the free set
    }
  }
}

TEST(SpringsFitted, CauchySolidCubeIsFittedExactlyInItsHomogeneousResponse) {
  // nu = 1/4 (lambda = mu) is the isotropic Cauchy solid: central springs can give its C
  // exactly (edges mu h/4, face diagonals mu h/2), and fem-q1i passes the patch test, so the
  // strain block of the fit is exact up to the weight's trade-off (1e3: measured 8.5e-7).
  const double E = 1000, nu = 0.25, mu = E / (2 * (1 + nu));
  const BrickNodes X = box(1, 1, 1);
  const SpringFit fit = fit_brick_springs(X, brick_stiffness(X, E, nu, BrickFormulation::q1i),
                                          kFittedStrainWeight);
  const Eigen::Matrix<double, 6, 6> C = homogeneous_stiffness(X, fit);
  Eigen::Matrix<double, 6, 6> C_iso = Eigen::Matrix<double, 6, 6>::Zero();
  C_iso.topLeftCorner<3, 3>().setConstant(mu);  // lambda = mu
  C_iso.diagonal() << 3 * mu, 3 * mu, 3 * mu, mu, mu, mu;
  EXPECT_LT((C - C_iso).norm(), 1e-5 * C_iso.norm()) << C;
  EXPECT_LT(fit.strain_residual, 1e-5);
  // The whole matrix cannot be matched: the incompatible brick bends without shear, a spring
  // brick cannot (measured residual 0.54).
  EXPECT_GT(fit.residual, 0.3);
  for (double k : fit.k) EXPECT_GE(k, 0.0);
  // The plain Frobenius fit of K (weight 1) gives up the homogeneous response for the bending
  // modes (measured strain residual 0.26): not consistent, hence the weight.
  const SpringFit plain =
      fit_brick_springs(X, brick_stiffness(X, E, nu, BrickFormulation::q1i), 1.0);
  EXPECT_GT(plain.strain_residual, 0.1);
}

TEST(SpringsFitted, CentralSpringsObeyCauchysRelations) {
  // For nu != 1/4 no spring brick is isotropic: C12 = C66 for any central springs, while the
  // material needs lambda != mu. The fit's strain residual says by how much (measured 0.121).
  const double E = 1000, nu = 0.3;
  const BrickNodes X = box(1, 1.2, 0.8);
  const SpringFit fit = fit_brick_springs(X, brick_stiffness(X, E, nu, BrickFormulation::q1i),
                                          kFittedStrainWeight);
  const Eigen::Matrix<double, 6, 6> C = homogeneous_stiffness(X, fit);
  EXPECT_NEAR(C(0, 1), C(3, 3), 1e-10 * C.norm());
  EXPECT_NEAR(C(1, 2), C(4, 4), 1e-10 * C.norm());
  EXPECT_NEAR(C(2, 0), C(5, 5), 1e-10 * C.norm());
  EXPECT_GT(fit.strain_residual, 0.05);
}

TEST(SpringsFitted, ModelSharesOneFitPerShapeAndReportsIt) {
  mesh::HexMesh m;
  m.nodes.resize(12, 3);
  for (int n = 0; n < 12; ++n) m.nodes.row(n) << n % 3, (n / 3) % 2, n / 6;
  m.bricks.resize(2, 8);
  m.bricks.row(0) << 0, 1, 3, 4, 6, 7, 9, 10;
  m.bricks.row(1) << 1, 2, 4, 5, 7, 8, 10, 11;
  m.sizes = Eigen::MatrixX3d::Ones(2, 3);
  FitReport report;
  const auto model = make_springs_fitted_model(m, {1000, 0.3, 1}, &report);
  EXPECT_EQ(report.shapes, 1);
  EXPECT_GT(report.residual, 0.0);
  EXPECT_EQ(model->num_nodes(), 12);
  // A rigid translation carries no force.
  const Eigen::VectorXd x = model->rest_positions() + Eigen::VectorXd::Constant(36, 0.1);
  EXPECT_LT(model->forces(x).norm(), 1e-9);
}
