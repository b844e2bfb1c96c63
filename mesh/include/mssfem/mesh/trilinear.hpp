#pragma once
// The geometry of the 8-node trilinear brick, in one place: its shape functions and their
// reference gradients, the Jacobian of its map, the Gauss rules on it, its volume (with the
// volume's derivatives in the current corners) and the Q1-consistent load weights. Every model
// and every load computation uses these.
//
// Corner order: a = sx + 2 sy + 4 sz, s(a) = (sx, sy, sz) in {0,1}^3 the corner of the unit cube
// (model.md section 1; HexMesh::bricks). A brick's corners X are one row per corner a, metres.
//
// Two reference coordinates, each with its own formulas (their results differ in the last bits,
// and each model keeps the one its results were computed with):
//  - s in [0,1]^3 (the unit cube; mesh/, mss/, the consistent mass):
//      N_a(s) = prod_d f_d,  f_d = s_d if s_d(a) = 1, else 1 - s_d,  x(s) = sum_a N_a(s) X_a;
//  - xi = 2 s - 1 in [-1,1]^3 (the bi-unit cube; the finite elements of models/):
//      N_a(xi) = 1/8 prod_d (1 + xi_d(a) xi_d),  xi_d(a) = 2 s_d(a) - 1 = +-1.
//
// Gauss rules (tensor products of the 2-point Gauss-Legendre rule, exact for integrands of degree
// <= 3 in each coordinate: every trilinear product N_a N_b det J):
//  - 2x2x2 on [0,1]^3: coordinates 1/2 -+ 1/(2 sqrt 3), weight 1/8 per point (sum 1, the unit
//    cube's volume); point q = qx + 2 qy + 4 qz (qx fastest), q_d = 0 the lower coordinate.
//  - 2x2x2 on [-1,1]^3: coordinates -+ 1/sqrt 3, weight 1 per point (sum 8), same point order.
//  - 2x2 on a face, [0,1]^2: coordinates as above, weight 1/4 per point.
//  - the centre point: s = (1/2, 1/2, 1/2), xi = 0, weight 1 (8 on [-1,1]^3); exact for the
//    brick's mean gradients, used for the incompatible modes' Jacobian J0 and the admissibility
//    test (trilinear_defect).
#include <Eigen/Core>
#include <array>
#include <functional>

namespace mssfem::mesh::trilinear {

using Corners = Eigen::Matrix<double, 8, 3>;         ///< row a: the position of corner a, metres
using Values = Eigen::Matrix<double, 8, 1>;          ///< N_a at one point, dimensionless
using Gradients = Eigen::Matrix<double, 8, 3>;       ///< row a: the gradient of N_a
using CornerVector = Eigen::Matrix<double, 24, 1>;   ///< entry 3 a + r: component r at corner a
using CornerMatrix = Eigen::Matrix<double, 24, 24>;  ///< row 3 a + r, column 3 b + k
/// The corners of a brick face, one row each, counter-clockwise seen from outside (the order of
/// mesh::face_corners), metres.
using FaceCorners = Eigen::Matrix<double, 4, 3>;
/// A field of the rest position: N/m^3 (body force) or Pa (traction) at a point, metres.
using FieldFn = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

/// s_d(a): bit d of a (0 or 1).
inline int corner_bit(int a, int d) {
  return (a >> d) & 1;
}
/// xi_d(a) = 2 s_d(a) - 1: +1 on the upper side of axis d, -1 on the lower.
inline double corner_sign(int a, int d) {
  return corner_bit(a, d) ? 1.0 : -1.0;
}
/// s(a), the corner of the unit cube.
inline Eigen::Vector3d corner_s(int a) {
  return Eigen::Vector3d(a & 1, (a >> 1) & 1, (a >> 2) & 1);
}
/// The factor f_d of N_a along axis d at coordinate s_d in [0, 1].
inline double factor(int a, int d, double s_d) {
  return corner_bit(a, d) ? s_d : 1 - s_d;
}

/// N_a(s) = (f_0 f_1) f_2, s in [0,1]^3.
inline Values values(const Eigen::Vector3d& s) {
  Values N;
  for (int a = 0; a < 8; ++a) N(a) = factor(a, 0, s(0)) * factor(a, 1, s(1)) * factor(a, 2, s(2));
  return N;
}

/// dN_a/ds_d = (xi_d(a) f_{d+1}) f_{d+2} (indices mod 3), s in [0,1]^3.
inline Gradients gradients(const Eigen::Vector3d& s) {
  Gradients dN;
  for (int a = 0; a < 8; ++a) {
    const double f[3] = {factor(a, 0, s(0)), factor(a, 1, s(1)), factor(a, 2, s(2))};
    for (int d = 0; d < 3; ++d) dN(a, d) = corner_sign(a, d) * f[(d + 1) % 3] * f[(d + 2) % 3];
  }
  return dN;
}

/// x(s) = sum_a N_a(s) X_a, summed in corner order, metres.
inline Eigen::Vector3d point(const Corners& X, const Eigen::Vector3d& s) {
  const Values N = values(s);
  Eigen::Vector3d x = Eigen::Vector3d::Zero();
  for (int a = 0; a < 8; ++a) x += N(a) * X.row(a).transpose();
  return x;
}

/// dx/ds at s: column d is dx/ds_d = sum_a X_a dN_a/ds_d (X^T times gradients(s)), metres.
inline Eigen::Matrix3d jacobian(const Corners& X, const Eigen::Vector3d& s) {
  return X.transpose() * gradients(s);
}

/// dN_a/dxi_d = xi_d(a) (1 + xi_{d+1}(a) xi_{d+1})(1 + xi_{d+2}(a) xi_{d+2}) / 8 (the factors in
/// axis order), xi in [-1,1]^3.
inline Gradients xi_gradients(const Eigen::Vector3d& xi) {
  Gradients g;
  for (int a = 0; a < 8; ++a) {
    const double s0 = corner_sign(a, 0), s1 = corner_sign(a, 1), s2 = corner_sign(a, 2);
    const double f0 = 1 + s0 * xi(0), f1 = 1 + s1 * xi(1), f2 = 1 + s2 * xi(2);
    g(a, 0) = s0 * f1 * f2 / 8;
    g(a, 1) = f0 * s1 * f2 / 8;
    g(a, 2) = f0 * f1 * s2 / 8;
  }
  return g;
}

/// The finite elements' Jacobian J = dN/dxi^T X: J(j, i) = dx_i/dxi_j (the transpose of
/// jacobian()'s layout), metres. dN/dx = dN/dxi J^-T.
inline Eigen::Matrix3d xi_jacobian(const Gradients& dN_dxi, const Corners& X) {
  return dN_dxi.transpose() * X;
}

/// The 2-point Gauss-Legendre coordinates on [0, 1], 1/2 -+ 1/(2 sqrt 3) (weight 1/2 each).
inline constexpr double kGaussS[2] = {0.5 - 0.5 / 1.7320508075688772,
                                      0.5 + 0.5 / 1.7320508075688772};
/// The weight of each point of the 2x2x2 rule on [0,1]^3.
inline constexpr double kGaussWeightS = 1.0 / 8;
/// 1/sqrt 3: the 2-point Gauss-Legendre coordinates on [-1, 1] are -+ this (weight 1 each).
inline constexpr double kGaussXi = 0.577350269189625764509148780502;

/// Point q = qx + 2 qy + 4 qz of the 2x2x2 rule on [0,1]^3.
inline Eigen::Vector3d gauss_point_s(int q) {
  return Eigen::Vector3d(kGaussS[q & 1], kGaussS[(q >> 1) & 1], kGaussS[(q >> 2) & 1]);
}
/// Point q = qx + 2 qy + 4 qz of the 2x2x2 rule on [-1,1]^3.
inline Eigen::Vector3d gauss_point_xi(int q) {
  return kGaussXi * Eigen::Vector3d((q & 1) ? 1 : -1, (q & 2) ? 1 : -1, (q & 4) ? 1 : -1);
}

/// gradients() at the 8 points of the 2x2x2 rule on [0,1]^3, in point order.
const std::array<Gradients, 8>& gauss_gradients();
/// xi_gradients() at the 8 points of the 2x2x2 rule on [-1,1]^3, in point order.
const std::array<Gradients, 8>& xi_gauss_gradients();

/// The volume of the trilinear brick with corners x (current or rest), m^3: the 2x2x2 rule on
/// [0,1]^3 of det F, F = dx/ds (exact: det F is of degree <= 2 in each coordinate), det F =
/// f0 . (f1 x f2) with f_j the columns of F.
double volume(const Corners& x);
/// The volume and, into g, dV/dx: sum over the points of w cof(F) grad N_a (d det F / dF =
/// cof F = [f1 x f2, f2 x f0, f0 x f1]), m^2.
double volume_and_gradient(const Corners& x, CornerVector& g);
/// d2V/dx_a dx_b = sum over the points of w (-[F (grad N_a x grad N_b)]_x), the Levi-Civita
/// form of the second derivative of det F (zero on the diagonal blocks), m.
CornerMatrix volume_hessian(const Corners& x);

/// int_brick N_a dV for the 8 corners, m^3: the 2x2x2 rule on [0,1]^3 of det J N_a (the
/// Q1-consistent share of a uniform body force; V / 8 each on a box; the points visited with
/// s_0 outermost).
Values load_weights(const Corners& X);
/// int_brick N_a b(x) dV for the 8 corners (one row each, N): the 2x2x2 rule on [0,1]^3 of a
/// body-force field b (N/m^3) of the rest position (points visited as load_weights; the point
/// x = X^T N is Eigen's product, whose sum order differs from point()'s in the last bits).
Eigen::Matrix<double, 8, 3> field_loads(const Corners& X, const FieldFn& field);

/// The bilinear face x(u, v) = (1-u)(1-v) X_0 + u(1-v) X_1 + u v X_2 + (1-u) v X_3, (u, v) in
/// [0,1]^2, N_i its four bilinear functions: int_face N_i dA, m^2, by the 2x2 rule of
/// |x_u x x_v| (area / 4 each on a parallelogram; exact when the face is planar): the
/// Q1-consistent share of a uniform traction.
Eigen::Vector4d face_load_weights(const FaceCorners& X);
/// int_face N_i t(x) dA for the 4 face corners (one row each, N) by the same rule, t a traction
/// field (Pa) of the rest position (x = X^T N as field_loads).
Eigen::Matrix<double, 4, 3> face_field_loads(const FaceCorners& X, const FieldFn& field);

/// The corners of the axis-aligned box [0, L], one row per corner a: X_a = s(a) * L, metres.
Corners box_corners(const Eigen::Vector3d& L);
/// gbar_a = (1 / V) int_box grad N_a dV of the box of sizes L: xi_i(a) / (4 L_i), 1/m.
Gradients box_mean_gradients(const Eigen::Vector3d& L);

}  // namespace mssfem::mesh::trilinear
