// mss-mc: the mode-corrected spring brick (mode_corrected.hpp; docs/models.md, section mss-mc).
#include "mssfem/models/mode_corrected.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/forces/springs_volume.hpp"

namespace mssfem::models {
namespace {

Eigen::Matrix3d cross_matrix(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0, -v(2), v(1), v(2), 0, -v(0), -v(1), v(0), 0;
  return m;
}

std::unique_ptr<mss::ForceModel> make_base(const mesh::HexMesh& mesh,
                                           const mesh::Material& material,
                                           const ModeCorrectedOptions& o) {
  if (o.base == McBase::springs_volume) return mss::make_springs_volume_model(mesh, material);
  mss::ModelOptions mo;
  mo.kind = mss::ModelKind::baudet;
  mo.rule = o.rule;
  mo.negative_stiffness = o.negative_stiffness;
  return mss::make_model(mesh, material, mo);
}

}  // namespace

McMatrix spring_brick_rest_tangent(const Eigen::Vector3d& L, const mesh::Material& material,
                                   const ModeCorrectedOptions& options) {
  const mesh::HexMesh one =
      mesh::build_hex_mesh(mesh::box_grid(Eigen::Vector3d::Zero(), L, {1, 1, 1}));
  const auto base = make_base(one, material, options);
  const Eigen::MatrixXd K(base->tangent(base->rest_positions()));
  McMatrix Kb;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      Kb.block<3, 3>(3 * a, 3 * b) = K.block<3, 3>(3 * one.bricks(0, a), 3 * one.bricks(0, b));
  return Kb;
}

McMatrix mode_correction_stiffness(const Eigen::Vector3d& L, const mesh::Material& material,
                                   const ModeCorrectedOptions& options) {
  mesh::validate(material);
  const BrickMatrix Kq = brick_stiffness(mesh::trilinear::box_corners(L), material.E, material.nu,
                                         BrickFormulation::q1i);
  const McMatrix Kc = Kq - spring_brick_rest_tangent(L, material, options);
  return Kc;
}

namespace {
/// The orthogonal polar factor R of F (Higham's iteration); false if det F <= 0 or not finite.
bool polar_factor(const Eigen::Matrix3d& F, Eigen::Matrix3d& R) {
  // Higham's Newton iteration X <- (zeta X + X^-T / zeta) / 2, X^-T = cof(X) / det X, with
  // determinant scaling zeta = |det X|^(-1/3) while |det X - 1| > 0.1 (nearer, the unscaled
  // iteration converges as fast and needs no cube root). Quadratic convergence:
  // the step after a change below 1e-8 is below 1e-16 of |R| = 1, so it stops there.
  R = F;
  double det = R.determinant();
  if (!std::isfinite(det) || !(det > 0)) return false;
  for (int it = 0; it < 40; ++it) {
    Eigen::Matrix3d cof;
    cof.col(0) = R.col(1).cross(R.col(2));
    cof.col(1) = R.col(2).cross(R.col(0));
    cof.col(2) = R.col(0).cross(R.col(1));
    det = R.col(0).dot(cof.col(0));
    const double zeta = std::abs(det - 1) > 0.1 ? std::cbrt(1.0 / det) : 1.0;
    const Eigen::Matrix3d next = (0.5 * zeta) * R + (0.5 / (zeta * det)) * cof;
    const double change = (next - R).cwiseAbs().maxCoeff();
    R = next;
    if (change <= 1e-8) break;
  }
  return true;
}
}  // namespace

bool polar_rotation(const Eigen::Matrix3d& F, Eigen::Matrix3d& R, Eigen::Matrix3d& S) {
  if (!polar_factor(F, R)) return false;
  S = R.transpose() * F;
  S = 0.5 * (S + S.transpose()).eval();
  return true;
}

bool mode_correction_forces(const McCorners& x, const Eigen::Vector3d& L, const McMatrix& Kc,
                            McVector& f, McMatrix* K) {
  // F column i = sum_a x_a (s_ai / 4 L_i): signed sums of the corners.
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) {
      if ((a >> i) & 1)
        F.col(i) += x.row(a).transpose();
      else
        F.col(i) -= x.row(a).transpose();
    }
  for (int i = 0; i < 3; ++i) F.col(i) *= 0.25 / L(i);
  Eigen::Matrix3d R;
  if (!polar_factor(F, R)) return false;
  const Eigen::RowVector3d xbar = x.colwise().mean();
  McVector y, z;
  for (int a = 0; a < 8; ++a) {
    z.segment<3>(3 * a) = R.transpose() * (x.row(a) - xbar).transpose();
    for (int i = 0; i < 3; ++i)  // X_a - Xbar = +-L_i / 2 on a box
      y(3 * a + i) = z(3 * a + i) - (((a >> i) & 1) ? 0.5 : -0.5) * L(i);
  }
  const McVector h = Kc.lazyProduct(y);  // unrolled fixed-size product, not Eigen's GEMV
  for (int a = 0; a < 8; ++a) f.segment<3>(3 * a) = -R * h.segment<3>(3 * a);
  if (!K) return true;
  // K = R K_c R^T - R (H - K_c Z) Omega (mode_corrected.hpp).
  McMatrix RKR;
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      RKR.block<3, 3>(3 * a, 3 * b) = R * Kc.block<3, 3>(3 * a, 3 * b) * R.transpose();
  Eigen::Matrix<double, 24, 3> H, Z;
  for (int a = 0; a < 8; ++a) {
    H.block<3, 3>(3 * a, 0) = cross_matrix(h.segment<3>(3 * a));
    Z.block<3, 3>(3 * a, 0) = cross_matrix(z.segment<3>(3 * a));
  }
  const Eigen::Matrix<double, 8, 3> g = mesh::trilinear::box_mean_gradients(L);
  Eigen::Matrix3d S = R.transpose() * F;
  S = 0.5 * (S + S.transpose()).eval();
  const Eigen::Matrix3d Ginv = (S.trace() * Eigen::Matrix3d::Identity() - S).inverse();
  Eigen::Matrix<double, 3, 24> Omega;
  for (int b = 0; b < 8; ++b)
    for (int k = 0; k < 3; ++k)
      Omega.col(3 * b + k) = Ginv * g.row(b).transpose().cross(R.row(k).transpose());
  Eigen::Matrix<double, 24, 3> M = H - Kc * Z;
  for (int a = 0; a < 8; ++a) M.block<3, 3>(3 * a, 0) = R * M.block<3, 3>(3 * a, 0);
  *K = RKR - M * Omega;
  return true;
}

ModeCorrectedModel::ModeCorrectedModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                                       const ModeCorrectedOptions& options)
    : bricks_(mesh.bricks), sizes_(mesh.sizes) {
  mesh::validate(material);
  const int nb = static_cast<int>(mesh.bricks.rows());
  // Box bricks only: K_q1i and the spring brick are built on the box of the brick's sizes.
  for (int b = 0; b < nb; ++b) {
    const Eigen::RowVector3d L = mesh.sizes.row(b), x0 = mesh.nodes.row(mesh.bricks(b, 0));
    const double tol = 1e-9 * L.maxCoeff();
    for (int a = 0; a < 8; ++a) {
      Eigen::RowVector3d expected = x0;
      for (int i = 0; i < 3; ++i)
        if ((a >> i) & 1) expected(i) += L(i);
      const double off = (mesh.nodes.row(mesh.bricks(b, a)) - expected).cwiseAbs().maxCoeff();
      if (!(off <= tol)) {
        std::ostringstream msg;
        msg << "mss-mc: brick " << b << " is not an axis-aligned box of its sizes (" << L(0)
            << " x " << L(1) << " x " << L(2) << " m): corner " << a << " is " << off
            << " m off (limit " << tol << " m); the incompatible-mode target stiffness is "
            << "defined here for box bricks only";
        throw InputError(msg.str());
      }
    }
  }
  base_ = make_base(mesh, material, options);
  // One K_c per distinct brick shape (sizes equal to 1e-12 relative).
  std::vector<Eigen::Vector3d> shapes;
  shape_.resize(nb);
  for (int b = 0; b < nb; ++b) {
    const Eigen::Vector3d L = mesh.sizes.row(b).transpose();
    int s = -1;
    for (int t = static_cast<int>(shapes.size()) - 1; t >= 0 && s < 0; --t)
      if ((shapes[t] - L).cwiseAbs().maxCoeff() <= 1e-12 * L.maxCoeff()) s = t;
    if (s < 0) {
      s = static_cast<int>(shapes.size());
      shapes.push_back(L);
      Kc_.push_back(mode_correction_stiffness(L, material, options));
    }
    shape_[b] = s;
  }
  // Greedy colouring: brick b takes the smallest colour none of its nodes has seen yet (a node's
  // bricks then all differ in colour). Colours are a bitmask per node (at most 64 colours; a
  // node of a hexahedral mesh has at most 8 bricks, so at most 8 * 7 + 1 are ever needed).
  const int nn = base_->num_nodes();
  std::vector<unsigned long long> used(static_cast<size_t>(nn), 0);
  std::vector<int> colour(static_cast<size_t>(nb));
  int colours = 0;
  for (int b = 0; b < nb; ++b) {
    unsigned long long taken = 0;
    for (int a = 0; a < 8; ++a) taken |= used[static_cast<size_t>(bricks_(b, a))];
    int c = 0;
    while (c < 64 && ((taken >> c) & 1ULL)) ++c;
    if (c == 64) throw std::logic_error("mss-mc: brick colouring needs more than 64 colours");
    colour[static_cast<size_t>(b)] = c;
    colours = std::max(colours, c + 1);
    for (int a = 0; a < 8; ++a) used[static_cast<size_t>(bricks_(b, a))] |= 1ULL << c;
  }
  colour_ptr_.assign(colours + 1, 0);
  for (int b = 0; b < nb; ++b) ++colour_ptr_[colour[static_cast<size_t>(b)] + 1];
  for (int c = 0; c < colours; ++c) colour_ptr_[c + 1] += colour_ptr_[c];
  colour_bricks_.resize(static_cast<size_t>(nb));
  std::vector<int> fill(colour_ptr_.begin(), colour_ptr_.end() - 1);
  for (int b = 0; b < nb; ++b) colour_bricks_[fill[colour[static_cast<size_t>(b)]]++] = b;
}

ModeCorrectedModel::~ModeCorrectedModel() = default;

void ModeCorrectedModel::check_size(const Eigen::VectorXd& x) const {
  if (x.size() != num_dofs())
    throw InputError("mss-mc: state has " + std::to_string(x.size()) + " entries, expected " +
                     std::to_string(num_dofs()));
}

McCorners ModeCorrectedModel::corners(const Eigen::VectorXd& x, int b) const {
  McCorners c;
  for (int a = 0; a < 8; ++a) c.row(a) = x.segment<3>(3 * bricks_(b, a)).transpose();
  return c;
}

namespace {
[[noreturn]] void inverted(int b) {
  throw SolverError("mss-mc: brick " + std::to_string(b) +
                    " is inverted or collapsed (det of its mean deformation gradient <= 0 or "
                    "not finite)");
}
}  // namespace

Eigen::VectorXd ModeCorrectedModel::correction_forces(const Eigen::VectorXd& x) const {
  check_size(x);
  const int nb = static_cast<int>(bricks_.rows());
  Eigen::VectorXd out = Eigen::VectorXd::Zero(num_dofs());
  int bad = nb;
  for (size_t c = 0; c + 1 < colour_ptr_.size(); ++c) {
#pragma omp parallel for schedule(static) reduction(min : bad)
    for (int i = colour_ptr_[c]; i < colour_ptr_[c + 1]; ++i) {
      const int b = colour_bricks_[static_cast<size_t>(i)];
      McVector f;
      if (!mode_correction_forces(corners(x, b), sizes_.row(b).transpose(), Kc_[shape_[b]], f)) {
        bad = std::min(bad, b);
        continue;
      }
      for (int a = 0; a < 8; ++a) out.segment<3>(3 * bricks_(b, a)) += f.segment<3>(3 * a);
    }
  }
  if (bad < nb) inverted(bad);
  return out;
}

Eigen::VectorXd ModeCorrectedModel::forces(const Eigen::VectorXd& x) const {
  return base_->forces(x) + correction_forces(x);
}

mss::SparseMatrix ModeCorrectedModel::tangent(const Eigen::VectorXd& x) const {
  check_size(x);
  const int nb = static_cast<int>(bricks_.rows());
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> trip(static_cast<size_t>(nb) * 576);
  int bad = nb;
#pragma omp parallel for schedule(static) reduction(min : bad)
  for (int b = 0; b < nb; ++b) {
    McVector f;
    McMatrix K;
    if (!mode_correction_forces(corners(x, b), sizes_.row(b).transpose(), Kc_[shape_[b]], f, &K)) {
      bad = std::min(bad, b);
      continue;
    }
    Triplet* t = trip.data() + 576 * static_cast<size_t>(b);
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 8; ++c)
        for (int r = 0; r < 3; ++r)
          for (int s = 0; s < 3; ++s)
            *t++ = Triplet(3 * bricks_(b, a) + r, 3 * bricks_(b, c) + s, K(3 * a + r, 3 * c + s));
  }
  if (bad < nb) inverted(bad);
  mss::SparseMatrix Kc(num_dofs(), num_dofs());
  Kc.setFromTriplets(trip.begin(), trip.end());  // sums duplicates in triplet order
  mss::SparseMatrix K = base_->tangent(x) + Kc;
  K.makeCompressed();
  return K;
}

std::unique_ptr<mss::ForceModel> make_mode_corrected_model(const mesh::HexMesh& mesh,
                                                           const mesh::Material& material,
                                                           const ModeCorrectedOptions& options) {
  return std::make_unique<ModeCorrectedModel>(mesh, material, options);
}

}  // namespace mssfem::models
