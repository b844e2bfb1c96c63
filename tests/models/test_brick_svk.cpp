// The finite-strain hyperelastic brick (models/brick_svk.hpp): its gradient and Hessian against
// finite differences, the small-strain limit (the linear Q1 brick), objectivity, a homogeneous
// uniaxial stretch against the closed form, inversion, bad input and the registry entry.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "../mss/mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/brick_svk.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {

ModelEntry fem_q1_svk();  // models/src/brick_svk.cpp (listed by registry/src/model_list.cpp)

namespace {

using materials::HyperelasticLaw;
constexpr HyperelasticLaw kLaws[] = {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean};
constexpr double kE = 1000.0, kNu = 0.3;
const mesh::Material kMaterial{kE, kNu, 1.0};

/// 2 x 1 x 1 unit cubes with the shared top node (1, 1, 1) moved by `shift`: two non-box bricks.
mesh::HexMesh two_bricks(const Eigen::Vector3d& shift) {
  mesh::HexMesh m = mss::testing::block(2, 1, 1, Eigen::Vector3d::Ones());
  for (int n = 0; n < m.num_nodes(); ++n)
    if ((m.nodes.row(n) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12)
      m.nodes.row(n) += shift.transpose();
  mesh::assign_box_sizes(m);
  EXPECT_EQ(mesh::first_non_box_brick(m), 0);
  return m;
}

/// x_n = R (I + H) X_n + t + 0.03 d_n: 10-15 % stretch and shear, a 0.6 rad rotation and a
/// non-homogeneous part d_n (|d_n| <= 1). det F stays near 1.15 > 0 (neo-Hookean is defined).
Eigen::VectorXd finite_deformation(const mesh::HexMesh& m) {
  Eigen::Matrix3d H;
  H << 0.15, 0.05, -0.08, -0.04, -0.10, 0.06, 0.07, 0.03, 0.12;
  const Eigen::Matrix3d RF =
      Eigen::AngleAxisd(0.6, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix() *
      (Eigen::Matrix3d::Identity() + H);
  Eigen::VectorXd x(3 * m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n) {
    const Eigen::Vector3d d(std::sin(1.9 * n + 0.2), std::cos(0.8 * n), std::sin(1.4 * n));
    x.segment<3>(3 * n) =
        RF * m.nodes.row(n).transpose() + Eigen::Vector3d(0.3, -0.2, 0.1) + 0.03 * d;
  }
  return x;
}

double max_abs(const Eigen::MatrixXd& a) {
  return a.cwiseAbs().maxCoeff();
}

// Central differences with h = 1e-5 at W ~ 60-80 J, |dW/dx| ~ 1e2 N, |K| ~ 8e2 N/m (E = 1000
// Pa, unit bricks): truncation h^2 |third derivative| / 6 ~ 1e-10 x 1e3 and round-off
// eps |W| / h ~ 2e-9 N (gradient), eps |g| / h ~ 3e-9 N/m (Hessian), i.e. <= ~1e-9 relative;
// 1e-7 relative leaves a 100x margin (measured: gradient 1.6e-10 / 1.7e-10, Hessian 5.0e-11 /
// 6.9e-11 relative, svk / neo-Hookean). A wrong factor or index in P, A or the assembly gives
// O(1) errors (checked: P in place of P^T fails here).
TEST(HyperelasticBrickModel, GradientAndHessianMatchFiniteDifferences) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  for (HyperelasticLaw law : kLaws) {
    SCOPED_TRACE(materials::law_name(law));
    const HyperelasticBrickModel model(m, kMaterial, law);
    const Eigen::VectorXd x = finite_deformation(m);
    const Eigen::VectorXd g = model.energy_gradient(x);
    const Eigen::MatrixXd K = Eigen::MatrixXd(model.energy_hessian(x));
    const double h = 1e-5;
    double gerr = 0, kerr = 0;
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      Eigen::VectorXd xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      gerr = std::max(gerr, std::abs(g(j) - (model.energy(xp) - model.energy(xm)) / (2 * h)));
      const Eigen::VectorXd col = (model.energy_gradient(xp) - model.energy_gradient(xm)) / (2 * h);
      kerr = std::max(kerr, max_abs(K.col(j) - col));
    }
    EXPECT_LT(gerr, 1e-7 * max_abs(g));
    EXPECT_LT(kerr, 1e-7 * max_abs(K));
    EXPECT_EQ(max_abs(model.forces(x) + g), 0.0);
    EXPECT_EQ(max_abs(Eigen::MatrixXd(model.tangent(x)) - K), 0.0);
    EXPECT_EQ(max_abs(K - K.transpose()), 0.0);  // symmetrized element matrices
    EXPECT_TRUE(model.symmetric_tangent());
    EXPECT_NEAR(model.masses().sum(),
                kMaterial.rho * mesh::brick_volume(m, 0) + kMaterial.rho * mesh::brick_volume(m, 1),
                1e-12);
  }
}

// At u ~ 1e-7 (brick size 1) the tangent differs from the linear Q1 stiffness K0 by the
// geometric and material terms linear in Grad u, ~1e-7 |K0|, and the gradient from K0 u by
// O(|u|^2) / |u| ~ 1e-7 relative; round-off in F - I is ~1e-16 / 1e-7 = 1e-9 relative. 1e-5
// leaves a 40x margin (measured: K 2.6e-7 / 1.4e-7, gradient 2.9e-7 / 1.5e-7, svk /
// neo-Hookean) and fails for a wrong Lame constant or weight (O(1); checked: unit Gauss weights
// in place of det J fail here). F = I + Grad u is exactly I at rest: zero energy and forces.
// The sparsity is LinearBrickModel's.
TEST(HyperelasticBrickModel, SmallDisplacementTangentIsTheLinearQ1Stiffness) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  const LinearBrickModel linear(m, kMaterial, BrickFormulation::q1);
  const Eigen::MatrixXd K0 = Eigen::MatrixXd(linear.stiffness());
  for (HyperelasticLaw law : kLaws) {
    SCOPED_TRACE(materials::law_name(law));
    const HyperelasticBrickModel model(m, kMaterial, law);
    Eigen::VectorXd u(model.num_dofs());
    for (Eigen::Index i = 0; i < u.size(); ++i)
      u(i) = 1e-7 * std::sin(3.7 * static_cast<double>(i) + 1);
    const Eigen::VectorXd x = model.rest_positions() + u;
    const mss::SparseMatrix Ks = model.tangent(x);
    EXPECT_LT((Eigen::MatrixXd(Ks) - K0).norm(), 1e-5 * K0.norm());
    EXPECT_LT((model.energy_gradient(x) - K0 * u).norm(), 1e-5 * (K0 * u).norm());
    EXPECT_EQ(model.energy(model.rest_positions()), 0.0);
    EXPECT_EQ(max_abs(model.forces(model.rest_positions())), 0.0);
    ASSERT_EQ(Ks.nonZeros(), linear.stiffness().nonZeros());
    for (Eigen::Index k = 0; k < Ks.nonZeros(); ++k)
      ASSERT_EQ(Ks.innerIndexPtr()[k], linear.stiffness().innerIndexPtr()[k]);
    for (Eigen::Index c = 0; c <= Ks.outerSize(); ++c)
      ASSERT_EQ(Ks.outerIndexPtr()[c], linear.stiffness().outerIndexPtr()[c]);
  }
}

// A 90 degree rotation about (1, 1, 1) plus a translation: F = R up to round-off ~1e-16, so
// Green's strain is ~1e-16, W <~ 1e-16 E V (the neo-Hookean terms cancel to round-off) and
// |f| ~ 1e-16 E size^2; 1e-10 of E V and of E size^2 is far above round-off (measured: W / (E V)
// = 3e-31 svk, 5e-18 neo-Hookean; max |f| / (E size^2) = 4e-16) and far below the linear brick's
// spurious response, which the test checks to be O(E V) (measured 1.9 E V), so the bound can
// fail for a model that is not objective.
TEST(HyperelasticBrickModel, RigidRotationIsStressFree) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d(1, 1, 1).normalized())
          .toRotationMatrix();
  Eigen::VectorXd x(3 * m.num_nodes());
  for (int n = 0; n < m.num_nodes(); ++n)
    x.segment<3>(3 * n) = R * m.nodes.row(n).transpose() + Eigen::Vector3d(0.5, -1, 2);
  const double V = mesh::brick_volume(m, 0) + mesh::brick_volume(m, 1), size = 1.0;
  for (HyperelasticLaw law : kLaws) {
    SCOPED_TRACE(materials::law_name(law));
    const HyperelasticBrickModel model(m, kMaterial, law);
    EXPECT_LT(std::abs(model.energy(x)), 1e-10 * kE * V);
    EXPECT_LT(max_abs(model.forces(x)), 1e-10 * kE * size * size);
  }
  EXPECT_GT(LinearBrickModel(m, kMaterial, BrickFormulation::q1).energy(x), 0.1 * kE * V);
}

// x = F X with F = diag(s, l2, l2) of the uniaxial closed form (materials::uniaxial_stress):
// P = diag(P_xx, 0, 0) everywhere, so the nodal forces dW/dx on the +x face sum to P_xx A and
// those on the lateral +y face to 0. The 2x2x2 rule integrates grad N_a det J exactly on
// trilinear bricks and the faces stay on their planes (the moved node slides along x), so both
// hold to round-off on the distorted mesh (measured <= 1.9e-15 relative to P_xx A); 1e-9
// leaves margin and fails for a wrong stress or quadrature weight (checked: unit Gauss weights
// in place of det J fail here).
TEST(HyperelasticBrickModel, HomogeneousUniaxialStretchGivesTheNominalStress) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.2, 0, 0));
  const double area = 1.0;  // rest area of the +x face (x = 2)
  for (HyperelasticLaw law : kLaws) {
    const HyperelasticBrickModel model(m, kMaterial, law);
    for (double s : {1.2, 0.85}) {
      SCOPED_TRACE(std::string(materials::law_name(law)) + " stretch " + std::to_string(s));
      const materials::UniaxialState st = materials::uniaxial_stress(law, kE, kNu, s);
      const Eigen::Vector3d F(s, st.lateral_stretch, st.lateral_stretch);
      Eigen::VectorXd x(3 * m.num_nodes());
      for (int n = 0; n < m.num_nodes(); ++n)
        x.segment<3>(3 * n) = F.cwiseProduct(m.nodes.row(n).transpose());
      const Eigen::VectorXd g = model.energy_gradient(x);
      double fx = 0, fy = 0;
      for (int n = 0; n < m.num_nodes(); ++n) {
        if (std::abs(m.nodes(n, 0) - 2) < 1e-12) fx += g(3 * n);
        if (std::abs(m.nodes(n, 1) - 1) < 1e-12) fy += g(3 * n + 1);
      }
      const double scale = std::abs(st.nominal_stress) * area;
      EXPECT_NEAR(fx, st.nominal_stress * area, 1e-9 * scale);
      EXPECT_LE(std::abs(fy), 1e-9 * scale);
      EXPECT_GT(scale, 0.05 * kE);  // a finite strain state, not a trivial zero
    }
  }
}

// Reflecting the mesh (x = diag(-1, 1, 1) X) gives det F = -1 at every Gauss point: the
// neo-Hookean energy is +inf and its gradient and tangent refuse, naming the first brick; SVK
// is defined there (E = 0: zero energy and forces), finite and without NaN.
TEST(HyperelasticBrickModel, InvertedStatesAreReportedForNeoHookeanOnly) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  Eigen::VectorXd x = mss::flatten(m.nodes);
  for (int n = 0; n < m.num_nodes(); ++n) x(3 * n) = -x(3 * n);
  const HyperelasticBrickModel nh(m, kMaterial, HyperelasticLaw::neo_hookean);
  EXPECT_EQ(nh.energy(x), std::numeric_limits<double>::infinity());
  try {
    nh.energy_gradient(x);
    FAIL() << "inverted neo-Hookean state accepted";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 0 inverted: det F = -1"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(nh.tangent(x), SolverError);
  const HyperelasticBrickModel svk(m, kMaterial, HyperelasticLaw::svk);
  EXPECT_LT(std::abs(svk.energy(x)), 1e-10 * kE);
  EXPECT_LT(max_abs(svk.forces(x)), 1e-10 * kE);
  // A collapsed state (every node at one plane x = 0): SVK stays finite.
  for (int n = 0; n < m.num_nodes(); ++n) x(3 * n) = 0;
  EXPECT_TRUE(std::isfinite(svk.energy(x)));
  EXPECT_TRUE(svk.forces(x).allFinite());
  EXPECT_TRUE(Eigen::MatrixXd(svk.tangent(x)).allFinite());
}

// tangent_into writes into K's own arrays when the pattern matches, and fills an empty K.
TEST(HyperelasticBrickModel, TangentIntoReusesStorage) {
  const mesh::HexMesh m = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  const HyperelasticBrickModel model(m, kMaterial, HyperelasticLaw::svk);
  const Eigen::VectorXd x = finite_deformation(m);
  mss::SparseMatrix K = model.tangent(model.rest_positions());
  const double* values = K.valuePtr();
  model.tangent_into(x, K);
  EXPECT_EQ(K.valuePtr(), values);
  EXPECT_EQ(max_abs(Eigen::MatrixXd(K) - Eigen::MatrixXd(model.tangent(x))), 0.0);
  mss::SparseMatrix empty;
  model.tangent_into(x, empty);
  EXPECT_EQ(max_abs(Eigen::MatrixXd(empty) - Eigen::MatrixXd(K)), 0.0);
  EXPECT_THROW(model.energy(Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(HyperelasticBrickModel, RejectsInvertedBricksAndBadMaterial) {
  mesh::HexMesh m = mss::testing::block(3, 1, 1, Eigen::Vector3d::Ones());
  std::swap(m.bricks(1, 0), m.bricks(1, 1));
  for (HyperelasticLaw law : kLaws) {
    try {
      HyperelasticBrickModel model(m, kMaterial, law);
      FAIL() << "inverted brick accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("brick 1:"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("det J"), std::string::npos) << e.what();
    }
  }
  const mesh::HexMesh ok = mss::testing::block(1, 1, 1, Eigen::Vector3d::Ones());
  const auto svk = HyperelasticLaw::svk;
  EXPECT_THROW(make_hyperelastic_brick_model(ok, mesh::Material{1000.0, 0.5, 1.0}, svk),
               InputError);
  EXPECT_THROW(make_hyperelastic_brick_model(ok, mesh::Material{0.0, 0.3, 1.0}, svk), InputError);
  EXPECT_THROW(make_hyperelastic_brick_model(ok, mesh::Material{1000.0, 0.3, -1.0}, svk),
               InputError);
  mesh::HexMesh flat = ok;
  flat.nodes.col(2).setZero();  // zero volume
  EXPECT_THROW(make_hyperelastic_brick_model(flat, kMaterial, svk), InputError);
}

TEST(HyperelasticBrickModel, RegistryEntry) {
  const ModelEntry e = fem_q1_svk();
  EXPECT_EQ(e.name, "fem-q1-svk");
  EXPECT_TRUE(e.geometrically_nonlinear);
  EXPECT_TRUE(e.passes_patch_test);
  EXPECT_FALSE(e.box_bricks_only);
  ASSERT_EQ(e.masses.size(), 2u);
  EXPECT_EQ(e.masses[1], MassKind::consistent);
  mesh::Problem p;
  p.mesh = two_bricks(Eigen::Vector3d(0.15, -0.1, 0.12));
  p.material = kMaterial;
  const auto model = e.make(p, ModelSettings{});
  const auto* hb = dynamic_cast<const HyperelasticBrickModel*>(model.get());
  ASSERT_NE(hb, nullptr);
  EXPECT_EQ(hb->law(), HyperelasticLaw::svk);
}

}  // namespace
}  // namespace mssfem::models
