// Corrective forces (model.md section 4; 2D analogue of section 3) and their analytic Jacobian.
#include "mssfem/mss/forces/corrective.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "mssfem/mesh/error.hpp"

// GCC 12 reports a false -Warray-bounds on Eigen's SSE loads of the small fixed-size members of
// BrickKinematics below (fixed-size 3x3 and 3-vectors, indices < 3 by construction).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

namespace mssfem::mss {
namespace {

inline double sgn(int a, int axis) {
  return ((a >> axis) & 1) ? 1.0 : -1.0;
}  // 2 s_axis - 1

/// Corner positions of element e (column a = corner a; 2D: the first 4 columns).
ElementPositions gather(const CorrectiveSet& s, int e, const Eigen::VectorXd& x) {
  ElementPositions xe = ElementPositions::Zero();
  for (int a = 0; a < s.num_corners(); ++a) xe.col(a) = x.segment<3>(3 * s.corners(e, a));
  return xe;
}

/// model.md section 4 steps 1-2 for element e at corner positions xe.
BrickKinematics kinematics(const CorrectiveSet& s, int e, const ElementPositions& xe) {
  BrickKinematics k;
  const int dim = s.dim, nc = s.num_corners();
  const double w = dim == 3 ? 0.25 : 0.5;  // 1 / (number of edges along an axis)
  const Eigen::Vector3d L = s.sizes.row(e).transpose();
  for (int a = 0; a < nc; ++a) {
    const Eigen::Vector3d xa = xe.col(a);
    for (int i = 0; i < dim; ++i) k.g.col(i) += w * sgn(a, i) * xa;  // step 1
  }
  for (int i = 0; i < dim; ++i) {
    k.len(i) = k.g.col(i).norm();
    if (!(k.len(i) > 0)) {
      throw SolverError("corrective forces: element " + std::to_string(e) +
                        " has collapsed along axis " + std::to_string(i));
    }
    k.d.col(i) = k.g.col(i) / k.len(i);
    k.eps(i) = k.len(i) / L(i) - 1;  // step 2
  }
  if (dim == 3) {
    const double V = L.prod();
    k.J = k.g.col(0).dot(k.g.col(1).cross(k.g.col(2))) / V;
    k.dJ.col(0) = k.g.col(1).cross(k.g.col(2)) / V;
    k.dJ.col(1) = k.g.col(2).cross(k.g.col(0)) / V;
    k.dJ.col(2) = k.g.col(0).cross(k.g.col(1)) / V;
    k.area << L(1) * L(2), L(2) * L(0), L(0) * L(1);
  } else {
    const double A = L(0) * L(1);
    const Eigen::Vector3d gx = k.g.col(0), gy = k.g.col(1);
    k.J = (gx.x() * gy.y() - gx.y() * gy.x()) / A;
    k.dJ.col(0) << gy.y() / A, -gy.x() / A, 0;
    k.dJ.col(1) << -gx.y() / A, gx.x() / A, 0;
    k.area << L(1), L(0), 0;  // unit thickness
  }
  return k;
}

/// F_i (step 3) and, if dF is given, dF_i/dg_m as row i, columns 3m..3m+2, by the set's law.
void face_forces(const CorrectiveLaw& law, const CorrectiveSet& s, int e, const BrickKinematics& k,
                 double load_scale, Eigen::Vector3d& F, FaceForceJacobian* dF) {
  F.setZero();
  if (dF) dF->setZero();
  law.face_forces(s, e, k, load_scale, F, dF);
}

}  // namespace

Eigen::Matrix3d corrective_coefficients(const Eigen::Vector3d& L, double nu) {
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  const double D = L.squaredNorm();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      if (i == j) continue;
      const int kk = 3 - i - j;
      const double li = L(i), lj = L(j), lk = L(kk);
      // model.md section 4 (twice the paper's eq. 10)
      c(i, j) = -(D * (nu * (lk * lk + li * li) - li * li) + 6 * nu * li * li * lk * lk) /
                (24 * li * lj * lk * lk);
    }
  return c;
}

Eigen::Matrix3d corrective_coefficients_2d(double lx, double ly, double nu) {
  Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
  c(0, 1) = lx * (1 - 3 * nu) / (4 * ly);  // model.md section 3: c_ij = i (1 - 3 nu) / (4 j)
  c(1, 0) = ly * (1 - 3 * nu) / (4 * lx);
  return c;
}

CorrectiveSet baudet_corrective(const mesh::HexMesh& mesh, double E, double nu,
                                CorrectiveRule rule) {
  const mesh::Material material{E, nu};
  mesh::validate_elastic(material, "baudet_corrective");
  validate_bricks(mesh);
  CorrectiveSet s;
  s.dim = 3;
  s.rule = rule;
  s.corners = mesh.bricks;
  s.sizes = mesh.sizes;
  s.lambda = material.lambda();
  s.mu = material.mu();
  s.applied = Eigen::MatrixX3d::Zero(mesh.num_bricks(), 3);
  s.c.reserve(static_cast<size_t>(mesh.num_bricks()));
  for (int b = 0; b < mesh.num_bricks(); ++b)
    s.c.push_back(corrective_coefficients(mesh.sizes.row(b).transpose(), nu));
  return s;
}

CorrectiveSet baudet_corrective_2d(const RectMesh& mesh, double E, double nu, CorrectiveRule rule) {
  const mesh::Material material{E, nu};
  mesh::validate_elastic(material, "baudet_corrective_2d");
  CorrectiveSet s;
  s.dim = 2;
  s.rule = rule;
  s.corners = Eigen::Matrix<int, Eigen::Dynamic, 8, Eigen::RowMajor>::Zero(mesh.num_cells(), 8);
  s.corners.leftCols<4>() = mesh.cells;
  s.sizes = Eigen::MatrixX3d::Ones(mesh.num_cells(), 3);
  s.sizes.leftCols<2>() = mesh.sizes;
  s.lambda = material.plane_stress_lambda();
  s.mu = material.mu();
  s.applied = Eigen::MatrixX3d::Zero(mesh.num_cells(), 3);
  for (int c = 0; c < mesh.num_cells(); ++c)
    s.c.push_back(corrective_coefficients_2d(mesh.sizes(c, 0), mesh.sizes(c, 1), nu));
  return s;
}

void set_applied_face_forces(CorrectiveSet& set, const Eigen::MatrixX3d& F) {
  if (F.rows() != set.num_elements()) {
    throw InputError("make_model: applied_face_forces has " + std::to_string(F.rows()) +
                     " rows, expected one per brick (" + std::to_string(set.num_elements()) + ")");
  }
  set.applied = F;
}

Eigen::MatrixX3d applied_face_forces(const mesh::HexMesh& mesh, const Eigen::MatrixX3d& loads) {
  if (loads.rows() != mesh.num_nodes()) {
    throw InputError("applied_face_forces: loads have " + std::to_string(loads.rows()) +
                     " rows, expected one per node (" + std::to_string(mesh.num_nodes()) + ")");
  }
  Eigen::MatrixX3d out = Eigen::MatrixX3d::Zero(mesh.num_bricks(), 3);
  for (int b = 0; b < mesh.num_bricks(); ++b)
    for (int i = 0; i < 3; ++i) {
      double F = 0;
      for (int a = 0; a < 8; ++a)
        if ((a >> i) & 1) F += loads(mesh.bricks(b, a), i);  // corners with s_i(a) = 1
      out(b, i) = F;
    }
  return out;
}

Eigen::Matrix<double, 3, 8> element_corrective_forces(const CorrectiveSet& s, int e,
                                                      const Eigen::VectorXd& x, double load_scale,
                                                      Eigen::Vector3d* F_out) {
  return element_corrective_forces(s, e, gather(s, e, x), load_scale, F_out);
}

Eigen::Matrix<double, 24, 24> element_corrective_jacobian(const CorrectiveSet& s, int e,
                                                          const Eigen::VectorXd& x,
                                                          double load_scale) {
  return element_corrective_jacobian(s, e, gather(s, e, x), load_scale);
}

Eigen::Matrix<double, 3, 8> element_corrective_forces(const CorrectiveSet& s, int e,
                                                      const ElementPositions& xe,
                                                      double load_scale, Eigen::Vector3d* F_out) {
  Eigen::Matrix<double, 3, 8> f = Eigen::Matrix<double, 3, 8>::Zero();
  const CorrectiveLaw& law = corrective_law(s.rule);
  if (!law.acts()) return f;
  const BrickKinematics k = kinematics(s, e, xe);
  Eigen::Vector3d F;
  face_forces(law, s, e, k, load_scale, F, nullptr);
  if (F_out) *F_out = F;
  const Eigen::Vector3d fj = s.c[static_cast<size_t>(e)].transpose() * F;  // f_j = sum_i c_ij F_i
  for (int a = 0; a < s.num_corners(); ++a)
    for (int j = 0; j < s.dim; ++j) f.col(a) += sgn(a, j) * fj(j) * k.d.col(j);  // step 4
  return f;
}

Eigen::Matrix<double, 24, 24> element_corrective_jacobian(const CorrectiveSet& s, int e,
                                                          const ElementPositions& xe,
                                                          double load_scale) {
  Eigen::Matrix<double, 24, 24> Jac = Eigen::Matrix<double, 24, 24>::Zero();
  const CorrectiveLaw& law = corrective_law(s.rule);
  if (!law.acts()) return Jac;
  const int dim = s.dim, nc = s.num_corners();
  const double w = dim == 3 ? 0.25 : 0.5;
  const BrickKinematics k = kinematics(s, e, xe);
  Eigen::Vector3d F;
  FaceForceJacobian dF;
  face_forces(law, s, e, k, load_scale, F, &dF);
  const Eigen::Matrix3d& c = s.c[static_cast<size_t>(e)];
  const Eigen::Vector3d fj = c.transpose() * F;
  const Eigen::Matrix<double, 3, 9> dfj = c.transpose() * dF;  // df_j/dg_m, row j
  // H_jm = d(f_j d_j)/dg_m = d_j (df_j/dg_m) + delta_jm f_j (I - d_j d_j^T) / |g_j|
  Eigen::Matrix3d H[3][3];
  for (int j = 0; j < dim; ++j)
    for (int m = 0; m < dim; ++m) {
      H[j][m] = k.d.col(j) * dfj.block<1, 3>(j, 3 * m);
      if (j == m)
        H[j][m] +=
            fj(j) * (Eigen::Matrix3d::Identity() - k.d.col(j) * k.d.col(j).transpose()) / k.len(j);
    }
  // Block (a, b) = w sum_j sum_m s_aj s_bm H_jm, summed over j first: R_am = w sum_j s_aj H_jm.
  for (int a = 0; a < nc; ++a) {
    Eigen::Matrix3d R[3];
    for (int m = 0; m < dim; ++m) {
      R[m] = w * sgn(a, 0) * H[0][m];
      for (int j = 1; j < dim; ++j) R[m] += w * sgn(a, j) * H[j][m];
    }
    for (int b = 0; b < nc; ++b) {
      Eigen::Matrix3d blk = sgn(b, 0) * R[0];
      for (int m = 1; m < dim; ++m) blk += sgn(b, m) * R[m];
      Jac.block<3, 3>(3 * a, 3 * b) = blk;
    }
  }
  return Jac;
}

}  // namespace mssfem::mss
