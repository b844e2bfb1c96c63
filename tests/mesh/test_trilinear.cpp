// The trilinear brick's geometry (mesh/trilinear.hpp): shape functions, gradients, Jacobian,
// Gauss rules, volumes and load weights against facts that hold for any trilinear brick.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "mssfem/mesh/trilinear.hpp"

namespace mssfem::mesh::trilinear {
namespace {

// Round-off tolerances: a sum of 8 products of numbers <= 1 is exact to a few 1e-16.
constexpr double kRound = 1e-14;

Eigen::Vector3d random_s(std::mt19937& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  return Eigen::Vector3d(U(rng), U(rng), U(rng));
}

// The distorted brick x(s) = A (s + beta s0 s1 s2 (1, 1, 1)) + c: an affine image of the unit
// cube with corner 7 pulled out by beta A (1, 1, 1), genuinely trilinear (no face planar).
// dx/ds = A (I + beta (1, 1, 1) g^T), g = (s1 s2, s0 s2, s0 s1), so
// det J = det A (1 + beta (s1 s2 + s0 s2 + s0 s1)) and V = det A (1 + 3 beta / 4).
struct Distorted {
  Eigen::Matrix3d A;
  Eigen::Vector3d c;
  double beta;
  Eigen::Vector3d map(const Eigen::Vector3d& s) const {
    return A * (s + beta * s(0) * s(1) * s(2) * Eigen::Vector3d::Ones()) + c;
  }
  Corners corners() const {
    Corners X;
    for (int a = 0; a < 8; ++a) X.row(a) = map(corner_s(a)).transpose();
    return X;
  }
  double det(const Eigen::Vector3d& s) const {
    return A.determinant() * (1 + beta * (s(1) * s(2) + s(0) * s(2) + s(0) * s(1)));
  }
  double volume() const { return A.determinant() * (1 + 0.75 * beta); }
};

/// int over [0,1]^3 of f(s) by the 3-point Gauss-Legendre rule per axis (exact to degree 5 per
/// coordinate: an independent check of the 2-point rule on integrands of degree <= 3).
template <class F>
double gauss3(const F& f) {
  const double p[3] = {0.5 - 0.5 * std::sqrt(0.6), 0.5, 0.5 + 0.5 * std::sqrt(0.6)};
  const double w[3] = {5.0 / 18, 8.0 / 18, 5.0 / 18};
  double sum = 0;
  for (int i = 0; i < 27; ++i)
    sum += w[i % 3] * w[(i / 3) % 3] * w[i / 9] *
           f(Eigen::Vector3d(p[i % 3], p[(i / 3) % 3], p[i / 9]));
  return sum;
}

Distorted distorted() {
  Distorted d;
  d.A << 1.2, 0.1, -0.2, 0.05, 0.9, 0.15, -0.1, 0.2, 1.1;
  d.c = Eigen::Vector3d(0.3, -1.0, 2.0);
  d.beta = 0.35;
  return d;
}

TEST(Trilinear, ShapeFunctionsAreAPartitionOfUnityAndInterpolateTheCorners) {
  std::mt19937 rng(1);
  for (int it = 0; it < 100; ++it) {
    const Eigen::Vector3d s = random_s(rng);
    const Values N = values(s);
    EXPECT_NEAR(N.sum(), 1.0, kRound);
    EXPECT_GE(N.minCoeff(), 0.0);  // s inside the cube
    // The gradients of a partition of unity sum to zero in both coordinates.
    EXPECT_LT(gradients(s).colwise().sum().cwiseAbs().maxCoeff(), kRound);
    EXPECT_LT(xi_gradients(2 * s - Eigen::Vector3d::Ones()).colwise().sum().cwiseAbs().maxCoeff(),
              kRound);
  }
  for (int a = 0; a < 8; ++a) {
    const Values N = values(corner_s(a));
    for (int b = 0; b < 8; ++b) EXPECT_EQ(N(b), a == b ? 1.0 : 0.0);  // N_b(s(a)) = delta_ab
  }
}

TEST(Trilinear, GradientsMatchFiniteDifferencesInBothCoordinates) {
  // N_a is linear in each coordinate, so a central difference has no truncation error: only
  // round-off ~ eps / h = 1e-10 (h = 1e-6).
  std::mt19937 rng(2);
  const double h = 1e-6;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector3d s = random_s(rng);
    const Gradients G = gradients(s);
    const Gradients Gxi = xi_gradients(2 * s - Eigen::Vector3d::Ones());
    for (int d = 0; d < 3; ++d) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(d);
      const Values fd = (values(s + e) - values(s - e)) / (2 * h);
      EXPECT_LT((G.col(d) - fd).cwiseAbs().maxCoeff(), 1e-9) << "axis " << d;
      // xi = 2 s - 1: dN/dxi = dN/ds / 2.
      EXPECT_LT((Gxi.col(d) - 0.5 * G.col(d)).cwiseAbs().maxCoeff(), kRound) << "axis " << d;
    }
  }
}

TEST(Trilinear, JacobianIsTheDerivativeOfTheMapOfADistortedBrick) {
  const Distorted d = distorted();
  const Corners X = d.corners();
  std::mt19937 rng(3);
  const double h = 1e-6;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector3d s = random_s(rng);
    // The map is trilinear, so point() reproduces it exactly up to round-off.
    EXPECT_LT((point(X, s) - d.map(s)).norm(), 1e-13);
    const Eigen::Matrix3d J = jacobian(X, s);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d e = h * Eigen::Vector3d::Unit(k);
      const Eigen::Vector3d fd = (point(X, s + e) - point(X, s - e)) / (2 * h);
      EXPECT_LT((J.col(k) - fd).norm(), 1e-8) << "column " << k;
    }
    EXPECT_NEAR(J.determinant(), d.det(s), 1e-13);
    // The finite elements' J(j, i) = dx_i/dxi_j = (dx/ds)^T / 2 (xi = 2 s - 1).
    const Eigen::Vector3d xi = 2 * s - Eigen::Vector3d::Ones();
    EXPECT_LT((xi_jacobian(xi_gradients(xi), X) - 0.5 * J.transpose()).cwiseAbs().maxCoeff(),
              1e-14);
  }
}

TEST(Trilinear, GaussRulesAreExactToDegreeThreePerCoordinateAndNoFurther) {
  // int_0^1 s^p ds = 1 / (p + 1): the 2-point rule is exact for p <= 3, not for p = 4.
  for (int p = 0; p <= 4; ++p) {
    double unit = 0, biunit = 0;
    for (int q = 0; q < 2; ++q) {
      unit += 0.5 * std::pow(kGaussS[q], p);
      biunit += std::pow((q ? 1 : -1) * kGaussXi, p);  // int_-1^1 xi^p = 2 / (p + 1), p even
    }
    const double exact = 1.0 / (p + 1), exact_xi = p % 2 ? 0.0 : 2.0 / (p + 1);
    if (p <= 3) {
      EXPECT_NEAR(unit, exact, kRound) << "degree " << p;
      EXPECT_NEAR(biunit, exact_xi, kRound) << "degree " << p;
    } else {
      EXPECT_GT(std::abs(unit - exact), 1e-3) << "degree 4 is beyond the rule";
    }
  }
  // 2x2x2: the weights sum to the cube's volume and int N_a N_b (trilinear products) is exact:
  // prod_d (1/3 if s_d(a) = s_d(b), else 1/6).
  Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
  for (int q = 0; q < 8; ++q) {
    const Values N = values(gauss_point_s(q));
    M += kGaussWeightS * N * N.transpose();
    EXPECT_LT((gauss_gradients()[static_cast<size_t>(q)] - gradients(gauss_point_s(q)))
                  .cwiseAbs()
                  .maxCoeff(),
              kRound);
    EXPECT_LT((gauss_point_xi(q) - (2 * gauss_point_s(q) - Eigen::Vector3d::Ones()))
                  .cwiseAbs()
                  .maxCoeff(),
              kRound);
  }
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b) {
      double exact = 1;
      for (int d = 0; d < 3; ++d) exact *= corner_bit(a, d) == corner_bit(b, d) ? 1.0 / 3 : 1.0 / 6;
      EXPECT_NEAR(M(a, b), exact, kRound) << a << ", " << b;
    }
}

TEST(Trilinear, VolumeOfADistortedBrickIsExact) {
  const Distorted d = distorted();
  const Corners X = d.corners();
  const double V = d.volume();
  EXPECT_NEAR(volume(X), V, 1e-14 * V);
  EXPECT_NEAR(load_weights(X).sum(), V, 1e-14 * V);
  CornerVector g;
  EXPECT_NEAR(volume_and_gradient(X, g), V, 1e-14 * V);
  // Translating the brick keeps V: the gradient sums to zero over the corners.
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int a = 0; a < 8; ++a) sum += g.segment<3>(3 * a);
  EXPECT_LT(sum.norm(), 1e-13);
  // V is a cubic polynomial of the corners, homogeneous of degree 3: x . dV/dx = 3 V (Euler)
  // once the brick is moved to have a corner at the origin (V is translation invariant).
  Corners X0 = X;
  for (int a = 0; a < 8; ++a) X0.row(a) -= X.row(0);
  volume_and_gradient(X0, g);
  double euler = 0;
  for (int a = 0; a < 8; ++a) euler += X0.row(a).dot(g.segment<3>(3 * a).transpose());
  EXPECT_NEAR(euler, 3 * V, 1e-13 * V);
  // The Hessian is the derivative of the gradient (exact: the gradient is quadratic in x).
  const CornerMatrix H = volume_hessian(X);
  const auto moved_gradient = [&X](int k, double dx) {
    Corners Y = X;
    Y(k / 3, k % 3) += dx;
    CornerVector gk;
    volume_and_gradient(Y, gk);
    return gk;
  };
  const double h = 1e-5;
  for (int k = 0; k < 24; ++k)
    EXPECT_LT(
        (H.col(k) - (moved_gradient(k, h) - moved_gradient(k, -h)) / (2 * h)).cwiseAbs().maxCoeff(),
        1e-9)
        << "column " << k;
  // A brick with random corners (no face planar): the 2-point rule of det J equals the 3-point
  // rule's (both exact), and an affine image of a box has V = det F V0.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(-0.2, 0.2);
  Corners Xr = box_corners(Eigen::Vector3d(1, 1.2, 0.8));
  Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
  for (int i = 0; i < 9; ++i) F(i / 3, i % 3) += U(rng);
  EXPECT_NEAR(volume(Xr * F.transpose()), F.determinant() * 0.96, 1e-14);
  for (int i = 0; i < 24; ++i) Xr(i / 3, i % 3) += U(rng);
  EXPECT_NEAR(volume(Xr),
              gauss3([&](const Eigen::Vector3d& s) { return jacobian(Xr, s).determinant(); }),
              1e-14);
  // A box: the product of its sizes, mean gradients xi_i(a) / (4 L_i).
  const Eigen::Vector3d L(0.7, 1.3, 0.4);
  EXPECT_NEAR(volume(box_corners(L)), L.prod(), kRound);
  Gradients mean = Gradients::Zero();
  for (int q = 0; q < 8; ++q) {
    const Eigen::Matrix3d J = jacobian(box_corners(L), gauss_point_s(q));
    mean += kGaussWeightS * gauss_gradients()[static_cast<size_t>(q)] * J.inverse();
  }
  EXPECT_LT((mean - box_mean_gradients(L)).cwiseAbs().maxCoeff(), kRound);
}

TEST(Trilinear, LoadWeightsIntegrateTheShapeFunctions) {
  const Distorted d = distorted();
  const Corners X = d.corners();
  // A constant body force b gives b int N_a dV on each corner.
  const Eigen::Vector3d b(1.0, -2.0, 0.5);
  const Eigen::Matrix<double, 8, 3> f = field_loads(X, [&](const Eigen::Vector3d&) { return b; });
  EXPECT_LT((f - load_weights(X) * b.transpose()).cwiseAbs().maxCoeff(), 1e-14);
  // A linear field b(x) = x_0: sum_a int N_a x_0 dV = int x_0 dV, the first moment, whose 3x3x3
  // Gauss value is exact for the (degree <= 3 per coordinate) integrand x_0(s) det J(s).
  const Eigen::Matrix<double, 8, 3> fx =
      field_loads(X, [](const Eigen::Vector3d& x) { return Eigen::Vector3d(x(0), 0, 0); });
  const double moment = gauss3([&](const Eigen::Vector3d& s) { return d.map(s)(0) * d.det(s); });
  EXPECT_NEAR(fx.col(0).sum(), moment, 1e-13);
  // A planar parallelogram face: a quarter of its area on each corner.
  FaceCorners F;
  F << 0, 0, 0, 2, 0, 0, 2.5, 1, 0, 0.5, 1, 0;
  EXPECT_LT((face_load_weights(F) - Eigen::Vector4d::Constant(0.5)).cwiseAbs().maxCoeff(), kRound);
}

}  // namespace
}  // namespace mssfem::mesh::trilinear
