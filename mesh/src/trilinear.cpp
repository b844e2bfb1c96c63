// The trilinear brick's Gauss tables, volume and load weights (trilinear.hpp).
#include "mssfem/mesh/trilinear.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

namespace mssfem::mesh::trilinear {
namespace {

/// cof F = [f1 x f2, f2 x f0, f0 x f1] (columns), so that d det F / dF = cof F.
Eigen::Matrix3d cofactor(const Eigen::Matrix3d& F) {
  Eigen::Matrix3d C;
  C.col(0) = F.col(1).cross(F.col(2));
  C.col(1) = F.col(2).cross(F.col(0));
  C.col(2) = F.col(0).cross(F.col(1));
  return C;
}

/// grad(point(q)) at the 8 points q of a 2x2x2 rule.
std::array<Gradients, 8> at_gauss_points(Gradients (*grad)(const Eigen::Vector3d&),
                                         Eigen::Vector3d (*point)(int)) {
  std::array<Gradients, 8> out;
  for (int q = 0; q < 8; ++q) out[static_cast<size_t>(q)] = grad(point(q));
  return out;
}

}  // namespace

const std::array<Gradients, 8>& gauss_gradients() {
  static const std::array<Gradients, 8> G = at_gauss_points(gradients, gauss_point_s);
  return G;
}

const std::array<Gradients, 8>& xi_gauss_gradients() {
  static const std::array<Gradients, 8> G = at_gauss_points(xi_gradients, gauss_point_xi);
  return G;
}

double volume(const Corners& x) {
  double V = 0;
  for (const Gradients& G : gauss_gradients()) {
    const Eigen::Matrix3d F = x.transpose() * G;                  // F_ij = dx_i/ds_j
    V += kGaussWeightS * F.col(0).dot(F.col(1).cross(F.col(2)));  // det F
  }
  return V;
}

double volume_and_gradient(const Corners& x, CornerVector& g) {
  Gradients G8 = Gradients::Zero();
  double V = 0;
  for (const Gradients& G : gauss_gradients()) {
    const Eigen::Matrix3d F = x.transpose() * G;
    const Eigen::Matrix3d C = cofactor(F);
    V += kGaussWeightS * F.col(0).dot(C.col(0));  // det F = f0 . (f1 x f2)
    G8 += kGaussWeightS * G * C.transpose();      // row a: (cof F grad N_a)^T
  }
  for (int a = 0; a < 8; ++a) g.segment<3>(3 * a) = G8.row(a).transpose();
  return V;
}

CornerMatrix volume_hessian(const Corners& x) {
  CornerMatrix H = CornerMatrix::Zero();
  for (const Gradients& G : gauss_gradients()) {
    const Eigen::Matrix3d F = x.transpose() * G;
    for (int a = 0; a < 8; ++a)
      for (int b = a + 1; b < 8; ++b) {
        const Eigen::Vector3d ga = G.row(a).transpose(), gb = G.row(b).transpose();
        const Eigen::Vector3d w = kGaussWeightS * F * ga.cross(gb);
        // H_ab(i, k) = e_ikm w_m = -[w]_x(i, k); H_ba = H_ab^T; H_aa = 0 (N_a x N_a = 0).
        Eigen::Matrix3d B;
        B << 0, w(2), -w(1), -w(2), 0, w(0), w(1), -w(0), 0;
        H.block<3, 3>(3 * a, 3 * b) += B;
        H.block<3, 3>(3 * b, 3 * a) += B.transpose();
      }
  }
  return H;
}

Values load_weights(const Corners& X) {
  Values w = Values::Zero();
  for (double u : kGaussS)
    for (double v : kGaussS)
      for (double t : kGaussS) {
        const Eigen::Vector3d s(u, v, t);
        w += 0.125 * jacobian(X, s).determinant() * values(s);
      }
  return w;
}

Eigen::Matrix<double, 8, 3> field_loads(const Corners& X, const FieldFn& field) {
  Eigen::Matrix<double, 8, 3> w = Eigen::Matrix<double, 8, 3>::Zero();
  for (double u : kGaussS)
    for (double v : kGaussS)
      for (double t : kGaussS) {
        const Eigen::Vector3d s(u, v, t);
        const Values N = values(s);
        const Eigen::Vector3d x = X.transpose() * N;
        w += 0.125 * jacobian(X, s).determinant() * N * field(x).transpose();
      }
  return w;
}

namespace {

/// The 2x2 rule on the face: sum_q w_q |x_u x x_v| N_i(q) (times field(x_q) when given), one
/// row per face corner.
Eigen::Matrix<double, 4, 3> face_quadrature(const FaceCorners& X, const FieldFn* field) {
  Eigen::Matrix<double, 4, 3> w = Eigen::Matrix<double, 4, 3>::Zero();
  for (double u : kGaussS)
    for (double v : kGaussS) {
      const Eigen::Vector4d N((1 - u) * (1 - v), u * (1 - v), u * v, (1 - u) * v);
      const Eigen::Vector3d xu =
          (-(1 - v) * X.row(0) + (1 - v) * X.row(1) + v * X.row(2) - v * X.row(3)).transpose();
      const Eigen::Vector3d xv =
          (-(1 - u) * X.row(0) - u * X.row(1) + u * X.row(2) + (1 - u) * X.row(3)).transpose();
      Eigen::RowVector3d t = Eigen::RowVector3d::Ones();
      if (field) t = (*field)((X.transpose() * N).eval()).transpose();
      w += 0.25 * xu.cross(xv).norm() * N * t;
    }
  return w;
}

}  // namespace

Eigen::Vector4d face_load_weights(const FaceCorners& X) {
  return face_quadrature(X, nullptr).col(0);
}

Eigen::Matrix<double, 4, 3> face_field_loads(const FaceCorners& X, const FieldFn& field) {
  return face_quadrature(X, &field);
}

Corners box_corners(const Eigen::Vector3d& L) {
  Corners X;
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) X(a, i) = corner_bit(a, i) ? L(i) : 0.0;
  return X;
}

Gradients box_mean_gradients(const Eigen::Vector3d& L) {
  Gradients g;
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) g(a, i) = corner_sign(a, i) / (4 * L(i));
  return g;
}

}  // namespace mssfem::mesh::trilinear
