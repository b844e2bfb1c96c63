// springs-fitted (springs_fitted.hpp): 28 pair springs per brick fitted by NNLS to fem-q1i.
#include "mssfem/models/springs_fitted.hpp"

#include <Eigen/Householder>
#include <Eigen/QR>
#include <cmath>
#include <limits>
#include <map>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::models {

const std::array<std::array<int, 2>, 28>& brick_corner_pairs() {
  // corner a = sx + 2 sy + 4 sz: edges differ in one bit, face diagonals in two, body in three.
  static const std::array<std::array<int, 2>, 28> pairs = [] {
    std::array<std::array<int, 2>, 28> p{};
    size_t n = 0;
    for (int bits = 1; bits <= 3; ++bits)
      for (int a = 0; a < 8; ++a)
        for (int b = a + 1; b < 8; ++b)
          if (__builtin_popcount(static_cast<unsigned>(a ^ b)) == bits) p[n++] = {a, b};
    return p;
  }();
  return pairs;
}

Eigen::Matrix<double, 24, 24> pair_spring_stiffness(const Eigen::Matrix<double, 8, 3>& X,
                                                    const std::array<double, 28>& k) {
  const auto& pairs = brick_corner_pairs();
  Eigen::Matrix<double, 24, 24> K = Eigen::Matrix<double, 24, 24>::Zero();
  for (size_t s = 0; s < pairs.size(); ++s) {
    const int a = pairs[s][0], b = pairs[s][1];
    const Eigen::Vector3d n = (X.row(b) - X.row(a)).transpose().normalized();
    const Eigen::Matrix3d nn = k[s] * n * n.transpose();
    K.block<3, 3>(3 * a, 3 * a) += nn;
    K.block<3, 3>(3 * b, 3 * b) += nn;
    K.block<3, 3>(3 * a, 3 * b) -= nn;
    K.block<3, 3>(3 * b, 3 * a) -= nn;
  }
  return K;
}

Eigen::VectorXd nnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b) {
  const Eigen::Index n = A.cols();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n);
  std::vector<bool> passive(static_cast<size_t>(n), false);
  const double tol = 1e-12 * A.cwiseAbs().maxCoeff() * std::max(1.0, b.cwiseAbs().maxCoeff()) *
                     static_cast<double>(A.rows());
  // Least squares on the passive columns, zero elsewhere.
  auto solve_passive = [&]() {
    std::vector<Eigen::Index> cols;
    for (Eigen::Index j = 0; j < n; ++j)
      if (passive[static_cast<size_t>(j)]) cols.push_back(j);
    Eigen::MatrixXd Ap(A.rows(), static_cast<Eigen::Index>(cols.size()));
    for (size_t c = 0; c < cols.size(); ++c) Ap.col(static_cast<Eigen::Index>(c)) = A.col(cols[c]);
    const Eigen::VectorXd zp = Ap.colPivHouseholderQr().solve(b);
    Eigen::VectorXd z = Eigen::VectorXd::Zero(n);
    for (size_t c = 0; c < cols.size(); ++c) z(cols[c]) = zp(static_cast<Eigen::Index>(c));
    return z;
  };
  for (Eigen::Index outer = 0; outer < 3 * n; ++outer) {
    const Eigen::VectorXd w = A.transpose() * (b - A * x);  // the dual (negative gradient)
    Eigen::Index t = -1;
    double wmax = tol;
    for (Eigen::Index j = 0; j < n; ++j)
      if (!passive[static_cast<size_t>(j)] && w(j) > wmax) wmax = w(j), t = j;
    if (t < 0) return x;  // Kuhn-Tucker conditions hold
    passive[static_cast<size_t>(t)] = true;
    for (Eigen::Index inner = 0; inner <= n; ++inner) {
      const Eigen::VectorXd z = solve_passive();
      double alpha = std::numeric_limits<double>::infinity();
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && z(j) <= 0) alpha = std::min(alpha, x(j) / (x(j) - z(j)));
      if (!std::isfinite(alpha)) {
        x = z;
        break;
      }
      x += alpha * (z - x);
      for (Eigen::Index j = 0; j < n; ++j)
        if (passive[static_cast<size_t>(j)] && x(j) <= 1e-15 * std::max(1.0, x.cwiseAbs().maxCoeff())) {
          passive[static_cast<size_t>(j)] = false;
          x(j) = 0;
        }
    }
  }
  throw SolverError("nnls: no convergence in " + std::to_string(3 * n) + " outer iterations");
}

SpringFit fit_brick_springs(const Eigen::Matrix<double, 8, 3>& X,
                            const Eigen::Matrix<double, 24, 24>& K_target, double strain_weight) {
  const auto& pairs = brick_corner_pairs();
  // An orthonormal basis Q = [rigid (6) | homogeneous strain (6) | higher modes (12)] of the
  // brick's displacements: both K_target and every spring vanish on the rigid block, and the
  // strain-strain block Q_s^T K Q_s is the brick's homogeneous (patch-test) stiffness.
  const Eigen::RowVector3d c = X.colwise().mean();
  Eigen::Matrix<double, 24, 12> modes = Eigen::Matrix<double, 24, 12>::Zero();
  for (int a = 0; a < 8; ++a) {
    const Eigen::Vector3d y = (X.row(a) - c).transpose();
    for (int r = 0; r < 3; ++r) modes(3 * a + r, r) = 1;  // translations
    const Eigen::Matrix3d W[3] = {
        (Eigen::Matrix3d() << 0, 0, 0, 0, 0, -1, 0, 1, 0).finished(),
        (Eigen::Matrix3d() << 0, 0, 1, 0, 0, 0, -1, 0, 0).finished(),
        (Eigen::Matrix3d() << 0, -1, 0, 1, 0, 0, 0, 0, 0).finished()};
    for (int r = 0; r < 3; ++r) modes.block<3, 1>(3 * a, 3 + r) = W[r] * y;  // rotations
    const int ij[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {2, 0}};
    for (int m = 0; m < 6; ++m) {  // u = eps y, symmetric unit strains
      Eigen::Matrix3d eps = Eigen::Matrix3d::Zero();
      eps(ij[m][0], ij[m][1]) = eps(ij[m][1], ij[m][0]) = 1;
      modes.block<3, 1>(3 * a, 6 + m) = eps * y;
    }
  }
  const Eigen::Matrix<double, 24, 24> Q =
      Eigen::HouseholderQR<Eigen::Matrix<double, 24, 12>>(modes).householderQ();
  // Rows: the entries of Q_d^T K Q_d (d = strain and higher modes, 18 x 18), the strain-strain
  // block weighted by strain_weight.
  const Eigen::Matrix<double, 24, 18> Qd = Q.rightCols<18>();
  Eigen::Matrix<double, 18, 18> w = Eigen::Matrix<double, 18, 18>::Ones();
  w.topLeftCorner<6, 6>().setConstant(strain_weight);
  Eigen::MatrixXd A(18 * 18, 28);
  for (size_t s = 0; s < pairs.size(); ++s) {
    std::array<double, 28> unit{};
    unit[s] = 1;
    const Eigen::Matrix<double, 24, 24> Ks = pair_spring_stiffness(X, unit);
    const Eigen::Matrix<double, 18, 18> Ms = w.cwiseProduct(Qd.transpose() * Ks * Qd);
    A.col(static_cast<Eigen::Index>(s)) = Eigen::Map<const Eigen::VectorXd>(Ms.data(), 18 * 18);
  }
  const Eigen::Matrix<double, 18, 18> Mt = w.cwiseProduct(Qd.transpose() * K_target * Qd);
  const Eigen::VectorXd k = nnls(A, Eigen::Map<const Eigen::VectorXd>(Mt.data(), 18 * 18));
  SpringFit fit;
  for (size_t s = 0; s < pairs.size(); ++s) fit.k[s] = k(static_cast<Eigen::Index>(s));
  const Eigen::Matrix<double, 24, 24> K_fit = pair_spring_stiffness(X, fit.k);
  fit.residual = (K_fit - K_target).norm() / K_target.norm();
  const Eigen::Matrix<double, 24, 6> Qs = Q.middleCols<6>(6);
  fit.strain_residual = (Qs.transpose() * (K_fit - K_target) * Qs).norm() /
                        (Qs.transpose() * K_target * Qs).norm();
  return fit;
}

std::unique_ptr<mss::ForceModel> make_springs_fitted_model(const mesh::HexMesh& mesh,
                                                           const mesh::Material& material,
                                                           FitReport* report,
                                                           double strain_weight) {
  mesh::validate(material);
  mss::validate_bricks(mesh);
  // One fit per brick shape (box sizes equal to 1e-12 of the largest): a lattice has one.
  std::map<std::array<long long, 3>, SpringFit> fits;
  const double scale = mesh.num_bricks() > 0 ? mesh.sizes.maxCoeff() : 1.0;
  std::vector<const SpringFit*> of_brick(static_cast<size_t>(mesh.num_bricks()));
  FitReport worst;
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const Eigen::Vector3d L = mesh.sizes.row(b).transpose();
    std::array<long long, 3> key;
    for (int d = 0; d < 3; ++d) key[static_cast<size_t>(d)] = std::llround(L(d) / scale * 1e12);
    auto it = fits.find(key);
    if (it == fits.end()) {
      const BrickNodes X = mesh::trilinear::box_corners(L);
      it = fits.emplace(key, fit_brick_springs(
                                 X, brick_stiffness(X, material.E, material.nu, BrickFormulation::q1i), strain_weight))
               .first;
      worst.residual = std::max(worst.residual, it->second.residual);
      worst.strain_residual = std::max(worst.strain_residual, it->second.strain_residual);
      ++worst.shapes;
    }
    of_brick[static_cast<size_t>(b)] = &it->second;
  }
  if (report) *report = worst;
  const auto& pairs = brick_corner_pairs();
  mss::SpringSet springs = mss::brick_pair_springs(
      mesh, std::vector<std::array<int, 2>>(pairs.begin(), pairs.end()),
      [&](int b, int i) { return of_brick[static_cast<size_t>(b)]->k[static_cast<size_t>(i)]; });
  return std::make_unique<mss::MassSpringModel>(mesh.nodes, std::move(springs),
                                                mss::lumped_masses(mesh, material.rho));
}

ModelEntry springs_fitted() {
  ModelEntry e;
  e.name = "springs-fitted";
  e.box_bricks_only = true;
  e.description =
      "28 springs per brick, stiffnesses >= 0 fitted (NNLS) to the fem-q1i element stiffness";
  e.make = [](const mesh::Problem& p, const ModelSettings&) {
    return make_springs_fitted_model(p.mesh, p.material);
  };
  e.solve = [](const mesh::Problem& p, const ModelSettings&, int load_steps) {
    mesh::validate(p);
    FitReport fit;
    auto model = make_springs_fitted_model(p.mesh, p.material, &fit);
    StaticRun r = solve_with_force_model(*model, p, load_steps);
    r.info["fit_residual"] = fit.residual;
    r.info["fit_strain_residual"] = fit.strain_residual;
    r.info["fit_shapes"] = fit.shapes;
    return r;
  };
  return e;
}

}  // namespace mssfem::models
