// Natural modes (mss::modal_analysis): a spring chain's closed-form spectrum through both the
// Lanczos and the dense path, the free Baudet brick's rigid and twist zero modes (model.md
// section 5), the modal assurance criterion, and bad input.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/linearized.hpp"
#include "mssfem/mss/solvers/modal.hpp"
#include "mssfem/mss/solvers/modes.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

// n equal masses m on a line joined by springs k, the first attached to a wall (fixed-free):
// omega_j = 2 sqrt(k/m) sin((2j - 1) pi / (2 (2n + 1))), j = 1..n. Embedded in 3D (x motion;
// y and z fixed); node 0 is the wall.
struct Chain {
  SparseMatrix K, M;
  std::vector<int> fixed;
};
Chain chain(int n, double k, double m) {
  const int N = n + 1;
  std::vector<Eigen::Triplet<double>> t;
  for (int e = 0; e < n; ++e) {
    const int a = 3 * e, b = 3 * (e + 1);
    t.emplace_back(a, a, k);
    t.emplace_back(b, b, k);
    t.emplace_back(a, b, -k);
    t.emplace_back(b, a, -k);
  }
  Chain c;
  c.K.resize(3 * N, 3 * N);
  c.K.setFromTriplets(t.begin(), t.end());
  c.M = lumped_mass_matrix(Eigen::VectorXd::Constant(N, m));
  c.fixed = {0, 1, 2};
  for (int i = 1; i < N; ++i) {
    c.fixed.push_back(3 * i + 1);
    c.fixed.push_back(3 * i + 2);
  }
  return c;
}

TEST(Modal, SpringChainClosedFormLanczosAndDense) {
  const int n = 400;
  const double k = 250.0, m = 0.01;
  const Chain c = chain(n, k, m);
  ModalOptions lanczos;
  lanczos.modes = 8;
  lanczos.dense_max_dofs = 0;  // force the sparse shift-invert path
  const ModalResult r = modal_analysis(c.K, c.M, c.fixed, lanczos);
  EXPECT_EQ(r.free_dofs, n);
  EXPECT_NE(r.solver.find("spectra-shift-invert/cholmod"), std::string::npos) << r.solver;
  for (int j = 1; j <= lanczos.modes; ++j) {
    const double w = 2 * std::sqrt(k / m) * std::sin((2 * j - 1) * std::numbers::pi / (2 * (2 * n + 1)));
    // Shift-invert Lanczos to tolerance 1e-10 on the Ritz values: 1e-9 relative is safe.
    EXPECT_NEAR(r.omega2(j - 1), w * w, 1e-9 * w * w) << "mode " << j;
    EXPECT_NEAR(r.frequency_hz(j - 1), w / (2 * std::numbers::pi), 1e-9 * w);
  }
  // M-orthonormal shapes, zero at the fixed DOFs.
  const Eigen::MatrixXd G = r.shapes.transpose() * c.M * r.shapes;
  EXPECT_LT((G - Eigen::MatrixXd::Identity(8, 8)).cwiseAbs().maxCoeff(), 1e-8);
  for (int d : c.fixed) EXPECT_EQ(r.shapes.row(d).norm(), 0.0);

  ModalOptions dense = lanczos;
  dense.dense_max_dofs = 1000;
  const ModalResult d = modal_analysis(c.K, c.M, c.fixed, dense);
  EXPECT_EQ(d.solver, "eigen-dense");
  EXPECT_LT(((d.omega2 - r.omega2).array() / r.omega2.array()).abs().maxCoeff(), 1e-9);
  for (int j = 0; j < 8; ++j) EXPECT_GT(modal_assurance(d.shapes.col(j), r.shapes.col(j)), 1 - 1e-9);
}

TEST(Modal, FreeBaudetBrickHasRigidAndTwistZeroModes) {
  // One free brick, 24 DOFs: 6 rigid modes plus, for the 16-spring Baudet brick, 3 twist
  // mechanisms (model.md section 5) at omega = 0; the 10th frequency is elastic.
  const mesh::Material mat{1000.0, 0.3, 1.0};
  for (CorrectiveRule rule : {CorrectiveRule::none, CorrectiveRule::trace}) {
    ModelOptions mo;
    mo.rule = rule;
    auto model = make_model(block(1, 1, 1, Eigen::Vector3d::Ones()), mat, mo);
    ModalOptions o;
    o.modes = 12;
    const ModalResult r = modal_analysis(*model, {}, o);
    const double scale = r.omega2(11);
    ASSERT_GT(scale, 0);
    for (int j = 0; j < 9; ++j) EXPECT_LT(std::abs(r.omega2(j)), 1e-9 * scale) << to_string(rule) << " mode " << j;
    EXPECT_GT(r.omega2(9), 1e-3 * scale) << to_string(rule);
    EXPECT_EQ(r.antisymmetry, 0.0);
    // The 9 zero modes span the 6 rigid motions.
    const Eigen::MatrixXd R = rigid_modes(model->rest_positions());
    const Eigen::MatrixXd Z = r.shapes.leftCols(9);
    const Eigen::MatrixXd P = Z * (Z.transpose() * Z).ldlt().solve(Z.transpose() * R);
    EXPECT_LT((P - R).norm(), 1e-8 * R.norm()) << to_string(rule);
  }
}

// The `deformation` rule's tangent is unsymmetric away from rest, but its rest tangent is
// symmetric to round-off: the modal problem about rest loses nothing to symmetrisation.
TEST(Modal, DeformationRuleRestTangentIsSymmetric) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  ModelOptions mo;
  mo.rule = CorrectiveRule::deformation;
  auto model = make_model(block(3, 2, 2, Eigen::Vector3d(1.0, 0.8, 1.3)), mat, mo);
  std::vector<int> fixed;
  for (int n = 0; n < model->num_nodes(); ++n)
    if (model->rest_positions()(3 * n) < 1e-12)
      for (int c = 0; c < 3; ++c) fixed.push_back(3 * n + c);
  ModalOptions o;
  o.modes = 6;
  const ModalResult r = modal_analysis(*model, fixed, o);
  EXPECT_EQ(model->symmetric_tangent(), false);
  EXPECT_LT(r.antisymmetry, 1e-13);
  Eigen::VectorXd x = model->rest_positions();
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += 0.05 * std::sin(1.7 * static_cast<double>(i));
  const SparseMatrix Kx = model->tangent(x);
  EXPECT_GT((Kx - SparseMatrix(Kx.transpose())).norm(), 1e-6 * Kx.norm());  // deformed: not
  EXPECT_TRUE(r.omega2.allFinite());
}

TEST(Modal, LinearizedModelIsTheRestTangentsQuadraticForm) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  ModelOptions mo;
  mo.rule = CorrectiveRule::deformation;
  auto model = make_model(block(2, 2, 1, Eigen::Vector3d(1.0, 0.8, 1.3)), mat, mo);
  const LinearizedModel lin(*model);
  EXPECT_LT(lin.antisymmetry(), 1e-13);
  const Eigen::VectorXd& X = lin.rest_positions();
  Eigen::VectorXd x = X;
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += 1e-3 * std::cos(0.9 * static_cast<double>(i));
  const SparseMatrix K = model->tangent(X);
  const Eigen::VectorXd u = x - X;
  // forces = -K0 u exactly; energy = 1/2 u'K0 u; the gradient is the energy's by central
  // differences (exact for a quadratic, up to round-off).
  EXPECT_LT((lin.forces(x) + K * u).norm(), 1e-12 * (K * u).norm());
  EXPECT_NEAR(lin.energy(x), 0.5 * u.dot(K * u), 1e-12 * std::abs(u.dot(K * u)));
  const Eigen::VectorXd g = lin.energy_gradient(x);
  for (int i : {0, 5, 17}) {
    Eigen::VectorXd e = Eigen::VectorXd::Zero(x.size());
    e(i) = 1e-4;
    const double fd = (lin.energy(x + e) - lin.energy(x - e)) / 2e-4;
    EXPECT_NEAR(fd, g(i), 1e-8 * g.cwiseAbs().maxCoeff()) << i;
  }
  EXPECT_EQ(lin.masses(), model->masses());
  EXPECT_THROW(lin.forces(Eigen::VectorXd::Zero(3)), InputError);
}

TEST(Modal, AssuranceCriterion) {
  Eigen::VectorXd a(6), b(6);
  a << 1, -2, 0.5, 3, 0, 1;
  b << 0, 1, 4, 0.5, -1, 2;
  EXPECT_NEAR(modal_assurance(a, a), 1.0, 1e-15);
  EXPECT_NEAR(modal_assurance(a, -3.5 * a), 1.0, 1e-15);  // scale and sign do not matter
  Eigen::VectorXd c(6);
  c << 2, 1, 0, 0, 0, 0;
  Eigen::VectorXd d(6);
  d << -1, 2, 0, 0, 0, 0;
  EXPECT_NEAR(modal_assurance(c, d), 0.0, 1e-15);  // orthogonal
  EXPECT_EQ(modal_assurance(a, Eigen::VectorXd::Zero(6)), 0.0);
  // Objectivity: rotating both fields node by node leaves the match unchanged.
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix();
  Eigen::VectorXd ra(6), rb(6);
  for (int n = 0; n < 2; ++n) {
    ra.segment<3>(3 * n) = Q * a.segment<3>(3 * n);
    rb.segment<3>(3 * n) = Q * b.segment<3>(3 * n);
  }
  EXPECT_NEAR(modal_assurance(ra, rb), modal_assurance(a, b), 1e-14);
  const double ab = a.dot(b);
  EXPECT_NEAR(modal_assurance(a, b), ab * ab / (a.squaredNorm() * b.squaredNorm()), 1e-15);
}

TEST(Modal, BadInputIsRefusedByName) {
  const Chain c = chain(4, 1.0, 1.0);
  ModalOptions o;
  o.modes = 5;  // 4 free DOFs
  try {
    modal_analysis(c.K, c.M, c.fixed, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("5 modes requested"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("4 free DOFs"), std::string::npos) << e.what();
  }
  o.modes = 0;
  EXPECT_THROW(modal_analysis(c.K, c.M, c.fixed, o), InputError);
  o.modes = 2;
  SparseMatrix M0 = c.M;
  M0.coeffRef(6, 6) = 0.0;  // node 2, x: free and massless
  try {
    modal_analysis(c.K, M0, c.fixed, o);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("free DOF 6 has mass 0"), std::string::npos) << e.what();
  }
  EXPECT_THROW(modal_analysis(c.K, c.M, {99}, o), InputError);
  SparseMatrix Kn = c.K;
  Kn.coeffRef(3, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(modal_analysis(Kn, c.M, c.fixed, o), InputError);
}

}  // namespace
}  // namespace mssfem::mss
