// Corrective forces (model.md section 4; 2D analogue of section 3) and their analytic Jacobian.
#include "mssfem/mss/corrective.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "mssfem/mesh/error.hpp"

// GCC 12 reports a false -Warray-bounds on Eigen's SSE loads of the small fixed-size members of
// Kinematics below (fixed-size 3x3 and 3-vectors, indices < 3 by construction).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Warray-bounds"
#endif

namespace mssfem::mss {
namespace {

inline double sgn(int a, int axis) {
  return ((a >> axis) & 1) ? 1.0 : -1.0;
}  // 2 s_axis - 1

/// Kinematics of one element: g_i, |g_i|, d_i, eps_i, J and dJ/dg_i.
struct Kinematics {
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();   // column i = g_i
  Eigen::Matrix3d d = Eigen::Matrix3d::Zero();   // column i = d_i
  Eigen::Matrix3d dJ = Eigen::Matrix3d::Zero();  // column i = dJ/dg_i
  Eigen::Vector3d len = Eigen::Vector3d::Ones(), eps = Eigen::Vector3d::Zero();
  Eigen::Vector3d area = Eigen::Vector3d::Zero();
  double J = 1;
};

Kinematics kinematics(const CorrectiveSet& s, int e, const Eigen::VectorXd& x) {
  Kinematics k;
  const int dim = s.dim, nc = s.num_corners();
  const double w = dim == 3 ? 0.25 : 0.5;  // 1 / (number of edges along an axis)
  const Eigen::Vector3d L = s.sizes.row(e).transpose();
  for (int a = 0; a < nc; ++a) {
    const Eigen::Vector3d xa = x.segment<3>(3 * s.corners(e, a));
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

/// F_i (step 3) and dF_i/dg_m as row i, columns 3m..3m+2.
void face_forces(const CorrectiveSet& s, int e, const Kinematics& k, double load_scale,
                 Eigen::Vector3d& F, Eigen::Matrix<double, 3, 9>* dF) {
  F.setZero();
  if (dF) dF->setZero();
  const int dim = s.dim;
  const Eigen::Vector3d L = s.sizes.row(e).transpose();
  for (int i = 0; i < dim; ++i) {
    switch (s.rule) {
      case CorrectiveRule::deformation:
        F(i) = k.area(i) * (s.lambda * (k.J - 1) + 2 * s.mu * k.eps(i));
        if (dF)
          for (int m = 0; m < dim; ++m) {
            Eigen::Vector3d r = s.lambda * k.dJ.col(m);
            if (m == i) r += 2 * s.mu * k.d.col(m) / L(m);
            dF->block<1, 3>(i, 3 * m) = k.area(i) * r.transpose();
          }
        break;
      case CorrectiveRule::trace:
        F(i) = k.area(i) * (s.lambda * k.eps.head(dim).sum() + 2 * s.mu * k.eps(i));
        if (dF)
          for (int m = 0; m < dim; ++m) {
            const double coef = s.lambda + (m == i ? 2 * s.mu : 0.0);
            dF->block<1, 3>(i, 3 * m) = k.area(i) * coef * k.d.col(m).transpose() / L(m);
          }
        break;
      case CorrectiveRule::applied:
        F(i) = load_scale * s.applied(e, i);
        break;
      case CorrectiveRule::none:
        break;
    }
  }
}

}  // namespace

CorrectiveRule parse_corrective_rule(const std::string& name) {
  if (name == "deformation") return CorrectiveRule::deformation;
  if (name == "trace") return CorrectiveRule::trace;
  if (name == "applied") return CorrectiveRule::applied;
  if (name == "none") return CorrectiveRule::none;
  throw InputError("corrective rule '" + name +
                   "' is unknown; expected deformation, trace, applied or none");
}

std::string to_string(CorrectiveRule r) {
  switch (r) {
    case CorrectiveRule::deformation:
      return "deformation";
    case CorrectiveRule::trace:
      return "trace";
    case CorrectiveRule::applied:
      return "applied";
    case CorrectiveRule::none:
      return "none";
  }
  return "?";
}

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
  validate_elastic(E, nu, "baudet_corrective");
  validate_bricks(mesh);
  CorrectiveSet s;
  s.dim = 3;
  s.rule = rule;
  s.corners = mesh.bricks;
  s.sizes = mesh.sizes;
  s.lambda = E * nu / ((1 + nu) * (1 - 2 * nu));
  s.mu = E / (2 * (1 + nu));
  s.applied = Eigen::MatrixX3d::Zero(mesh.num_bricks(), 3);
  s.c.reserve(static_cast<size_t>(mesh.num_bricks()));
  for (int b = 0; b < mesh.num_bricks(); ++b)
    s.c.push_back(corrective_coefficients(mesh.sizes.row(b).transpose(), nu));
  return s;
}

CorrectiveSet baudet_corrective_2d(const RectMesh& mesh, double E, double nu, CorrectiveRule rule) {
  validate_elastic(E, nu, "baudet_corrective_2d");
  CorrectiveSet s;
  s.dim = 2;
  s.rule = rule;
  s.corners = Eigen::Matrix<int, Eigen::Dynamic, 8, Eigen::RowMajor>::Zero(mesh.num_cells(), 8);
  s.corners.leftCols<4>() = mesh.cells;
  s.sizes = Eigen::MatrixX3d::Ones(mesh.num_cells(), 3);
  s.sizes.leftCols<2>() = mesh.sizes;
  s.lambda = E * nu / (1 - nu * nu);  // plane stress
  s.mu = E / (2 * (1 + nu));
  s.applied = Eigen::MatrixX3d::Zero(mesh.num_cells(), 3);
  for (int c = 0; c < mesh.num_cells(); ++c)
    s.c.push_back(corrective_coefficients_2d(mesh.sizes(c, 0), mesh.sizes(c, 1), nu));
  return s;
}

Eigen::Matrix<double, 3, 8> element_corrective_forces(const CorrectiveSet& s, int e,
                                                      const Eigen::VectorXd& x, double load_scale,
                                                      Eigen::Vector3d* F_out) {
  Eigen::Matrix<double, 3, 8> f = Eigen::Matrix<double, 3, 8>::Zero();
  if (s.rule == CorrectiveRule::none) return f;
  const Kinematics k = kinematics(s, e, x);
  Eigen::Vector3d F;
  face_forces(s, e, k, load_scale, F, nullptr);
  if (F_out) *F_out = F;
  const Eigen::Vector3d fj = s.c[static_cast<size_t>(e)].transpose() * F;  // f_j = sum_i c_ij F_i
  for (int a = 0; a < s.num_corners(); ++a)
    for (int j = 0; j < s.dim; ++j) f.col(a) += sgn(a, j) * fj(j) * k.d.col(j);  // step 4
  return f;
}

Eigen::Matrix<double, 24, 24> element_corrective_jacobian(const CorrectiveSet& s, int e,
                                                          const Eigen::VectorXd& x,
                                                          double load_scale) {
  Eigen::Matrix<double, 24, 24> Jac = Eigen::Matrix<double, 24, 24>::Zero();
  if (s.rule == CorrectiveRule::none) return Jac;
  const int dim = s.dim, nc = s.num_corners();
  const double w = dim == 3 ? 0.25 : 0.5;
  const Kinematics k = kinematics(s, e, x);
  Eigen::Vector3d F;
  Eigen::Matrix<double, 3, 9> dF;
  face_forces(s, e, k, load_scale, F, &dF);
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
