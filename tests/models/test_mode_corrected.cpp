// mss-mc: the correction stiffness K_c, the corotational force and its tangent, pure bending,
// and the model's rest tangent against the incompatible-mode brick's.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <string>

#include "../mss/mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/mode_corrected.hpp"
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/forces/springs_volume.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

using namespace mssfem;
using namespace mssfem::models;

namespace {

McCorners box(const Eigen::Vector3d& L) {
  return mssfem::mesh::trilinear::box_corners(L);
}

/// Columns 0-5: rigid translations and infinitesimal rotations about the centroid; 6-11:
/// homogeneous strains xx, yy, zz, xy, yz, zx (u = eps (X - Xbar)).
Eigen::Matrix<double, 24, 12> rigid_and_strain_modes(const McCorners& X) {
  Eigen::Matrix<double, 24, 12> P;
  const Eigen::Vector3d c = X.colwise().mean().transpose();
  const int ij[6][2] = {{0, 0}, {1, 1}, {2, 2}, {0, 1}, {1, 2}, {2, 0}};
  for (int a = 0; a < 8; ++a) {
    const Eigen::Vector3d x = X.row(a).transpose() - c;
    for (int k = 0; k < 3; ++k) {
      P.block<3, 1>(3 * a, k) = Eigen::Vector3d::Unit(k);
      P.block<3, 1>(3 * a, 3 + k) = Eigen::Vector3d::Unit(k).cross(x);
    }
    for (int m = 0; m < 6; ++m) {
      Eigen::Matrix3d e = Eigen::Matrix3d::Zero();
      e(ij[m][0], ij[m][1]) = e(ij[m][1], ij[m][0]) = 1;
      P.block<3, 1>(3 * a, 6 + m) = e * x;
    }
  }
  return P;
}

Eigen::Matrix3d rotation(const Eigen::Vector3d& axis, double angle) {
  return Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
}

const mesh::Material kSteelish{1000.0, 0.3, 1.0};

}  // namespace

// K_c = K_q1i - K_s annihilates the 6 rigid modes (both stiffnesses are exact for them) and the
// 3 normal strains. It does not annihilate homogeneous shear: the springs-volume brick has the
// isotropic shear energy (u^T K_c u = 0 for every homogeneous strain, it is calibrated so), but
// its diagonals carry the shear to the corners as forces along the diagonals, not as the
// element's consistent nodal forces. Measured |K_c e| / (|K_c| |e|): rigid <= 1.1e-16, normal
// strains <= 5.3e-16, shear 0.094 (cube), 0.117-0.149 (1 x 0.8 x 1.3). Over Baudet's brick the
// shear energy is matched only on cubes (G is approximate on boxes).
TEST(ModeCorrection, AnnihilatesRigidModesAndNormalStrainsNotShear) {
  for (const Eigen::Vector3d& L : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 0.8, 1.3)}) {
    for (double nu : {-0.5, 0.0, 0.3, 0.45}) {
      SCOPED_TRACE(testing::Message() << "L = " << L.transpose() << ", nu = " << nu);
      const mesh::Material mat{1000.0, nu, 1.0};
      const McMatrix Kc = mode_correction_stiffness(L, mat, {});
      const McMatrix Kq = brick_stiffness(box(L), mat.E, mat.nu, BrickFormulation::q1i);
      const Eigen::Matrix<double, 24, 12> P = rigid_and_strain_modes(box(L));
      EXPECT_LT((Kc - Kc.transpose()).norm(), 1e-12 * Kq.norm());
      for (int j = 0; j < 9; ++j)
        EXPECT_LT((Kc * P.col(j)).norm(), 1e-12 * Kq.norm() * P.col(j).norm()) << "mode " << j;
      for (int j = 6; j < 12; ++j)
        EXPECT_LT(std::abs(P.col(j).dot(Kc * P.col(j))),
                  1e-12 * std::abs(P.col(j).dot(Kq * P.col(j))))
            << "strain energy of mode " << j;
      for (int j = 9; j < 12; ++j)
        EXPECT_GT((Kc * P.col(j)).norm(), 0.05 * Kc.norm() * P.col(j).norm()) << "shear " << j;
      // The rank: 24 - 6 rigid - 3 normal strains = 15 (the shear modes are in its range).
      Eigen::JacobiSVD<McMatrix> svd(Kc);
      const auto& sv = svd.singularValues();
      int rank = 0;
      for (int i = 0; i < 24; ++i) rank += sv(i) > 1e-10 * sv(0);
      EXPECT_EQ(rank, 15);
    }
  }
}

TEST(ModeCorrection, PolarRotationRecoversRAndS) {
  const Eigen::Matrix3d R0 = rotation(Eigen::Vector3d(1, -2, 0.5), 2.1);
  Eigen::Matrix3d S0;
  S0 << 1.3, 0.2, -0.1, 0.2, 0.7, 0.05, -0.1, 0.05, 1.1;
  Eigen::Matrix3d R, S;
  ASSERT_TRUE(polar_rotation(R0 * S0, R, S));
  EXPECT_LT((R - R0).norm(), 1e-14);
  EXPECT_LT((S - S0).norm(), 1e-14);
  EXPECT_FALSE(polar_rotation(-Eigen::Matrix3d::Identity(), R, S));  // inverted
  EXPECT_FALSE(polar_rotation(Eigen::Matrix3d::Zero(), R, S));       // collapsed
}

// Objectivity: f_c = 0 under any rigid motion (including a 90 degree rotation), and f_c
// rotates with the brick: f_c(Q x + t) = Q f_c(x).
TEST(ModeCorrection, RigidMotionGivesZeroForceAndForcesRotateWithTheBrick) {
  const Eigen::Vector3d L(1, 0.8, 1.3);
  const McCorners X = box(L);
  const McMatrix Kc = mode_correction_stiffness(L, kSteelish, {});
  const double scale = Kc.norm() * L.maxCoeff();
  for (const Eigen::Matrix3d& Q :
       {rotation(Eigen::Vector3d::UnitZ(), M_PI / 2), rotation(Eigen::Vector3d(1, 1, 1), 2.5),
        rotation(Eigen::Vector3d(0.3, -1, 0.2), M_PI)}) {
    McCorners x = (X * Q.transpose()).rowwise() + Eigen::RowVector3d(0.3, -2, 5);
    McVector f;
    ASSERT_TRUE(mode_correction_forces(x, L, Kc, f));
    EXPECT_LT(f.norm(), 1e-13 * scale);
    // A deformed state, then the same state rigidly moved.
    McCorners xd = X;
    for (int a = 0; a < 8; ++a)
      xd.row(a) +=
          0.05 * Eigen::RowVector3d(std::sin(a + 1.0), std::cos(2.0 * a), std::sin(3.0 * a));
    McVector fd, fq;
    ASSERT_TRUE(mode_correction_forces(xd, L, Kc, fd));
    x = (xd * Q.transpose()).rowwise() + Eigen::RowVector3d(1, 2, 3);
    ASSERT_TRUE(mode_correction_forces(x, L, Kc, fq));
    for (int a = 0; a < 8; ++a)
      EXPECT_LT((fq.segment<3>(3 * a) - Q * fd.segment<3>(3 * a)).norm(), 1e-12 * fd.norm());
  }
}

// The exact tangent (with the rotation's variation) against central differences at a deformed,
// rotated state (truncation O(h^2) ~ 1e-10 relative with h = 1e-6); at rest it is K_c.
TEST(ModeCorrection, TangentMatchesFiniteDifferences) {
  const Eigen::Vector3d L(1, 0.8, 1.3);
  const McCorners X = box(L);
  const McMatrix Kc = mode_correction_stiffness(L, kSteelish, {});
  McCorners x = X * rotation(Eigen::Vector3d(1, 2, -1), 0.9).transpose();
  for (int a = 0; a < 8; ++a)
    x.row(a) += 0.12 * Eigen::RowVector3d(std::sin(a + 0.5), std::cos(1.7 * a), std::sin(2.9 * a));
  McVector f;
  McMatrix K;
  ASSERT_TRUE(mode_correction_forces(x, L, Kc, f, &K));
  McMatrix Kfd;
  const double h = 1e-6;
  for (int j = 0; j < 24; ++j) {
    McCorners xp = x, xm = x;
    xp(j / 3, j % 3) += h;
    xm(j / 3, j % 3) -= h;
    McVector fp, fm;
    ASSERT_TRUE(mode_correction_forces(xp, L, Kc, fp));
    ASSERT_TRUE(mode_correction_forces(xm, L, Kc, fm));
    Kfd.col(j) = -(fp - fm) / (2 * h);
  }
  EXPECT_LT((K - Kfd).norm(), 1e-7 * K.norm());
  // Dropping the rotation's variation (R K_c R^T alone) is measurably worse here.
  McMatrix RKR;
  Eigen::Matrix3d R, S;
  Eigen::Matrix<double, 8, 3> g;
  for (int a = 0; a < 8; ++a)
    for (int i = 0; i < 3; ++i) g(a, i) = ((a >> i) & 1 ? 1.0 : -1.0) / (4 * L(i));
  ASSERT_TRUE(polar_rotation(x.transpose() * g, R, S));
  for (int a = 0; a < 8; ++a)
    for (int b = 0; b < 8; ++b)
      RKR.block<3, 3>(3 * a, 3 * b) = R * Kc.block<3, 3>(3 * a, 3 * b) * R.transpose();
  EXPECT_GT((RKR - Kfd).norm(), 1e-3 * K.norm());
  ASSERT_TRUE(mode_correction_forces(X, L, Kc, f, &K));
  EXPECT_LT((K - Kc).norm(), 1e-13 * Kc.norm());
  EXPECT_LT(f.norm(), 1e-13 * Kc.norm());
}

// On a mesh of unequal boxes the model's assembled rest tangent is the incompatible-mode
// brick's global stiffness (spring brick + K_c = K_q1i brick by brick), and its forces near rest
// are -K_q1i u to second order.
TEST(ModeCorrectedModel, RestTangentIsTheIncompatibleModeStiffness) {
  const mesh::HexMesh m = mss::testing::block(3, 2, 2, Eigen::Vector3d(0.5, 0.4, 0.6));
  for (McBase base : {McBase::springs_volume, McBase::baudet}) {
    SCOPED_TRACE(std::string(kMcBases.name(base)));
    ModeCorrectedOptions o;
    o.base = base;
    const ModeCorrectedModel model(m, kSteelish, o);
    EXPECT_EQ(model.num_shapes(), 1);
    const LinearBrickModel q1i(m, kSteelish, BrickFormulation::q1i);
    const Eigen::VectorXd& X = model.rest_positions();
    const Eigen::MatrixXd K(model.tangent(X)), Kq(q1i.stiffness());
    EXPECT_LT((K - Kq).norm(), 1e-12 * Kq.norm());
    Eigen::VectorXd u(X.size());
    for (Eigen::Index i = 0; i < u.size(); ++i) u(i) = std::sin(1.3 * static_cast<double>(i));
    // Second order: the residual falls 100x when the amplitude falls 10x.
    const auto residual = [&](double t) {
      return (model.forces(X + t * u) + Kq * (t * u)).norm() / (t * (Kq * u).norm());
    };
    const double r3 = residual(1e-3), r4 = residual(1e-4);
    EXPECT_NEAR(r3 / r4, 10.0, 1.0);
  }
}

namespace {
// Pure bending of one brick of length 1.2 and section 1 x 1 at nu = 0: the consistent end loads of
// sigma_xx = M (z - zc) / I on x = Lb, the x = 0 face held at the exact field (u = 0 there).
struct OneBrickBending {
  Eigen::Vector3d L{1.2, 1.0, 1.0};         // Baudet's edge springs need Lx < 1.28 at nu = 0
  double E = 1000, I = 1.0 / 12, M = 1e-4;  // small: geometric nonlinearity ~ 1e-7 of theta
  mesh::HexMesh mesh = mss::testing::block(1, 1, 1, L);
  /// End rotation theta = M L / (E I) (Euler-Bernoulli) from the model's displacements.
  double end_rotation(mss::ForceModel& model) const {
    Eigen::VectorXd f = Eigen::VectorXd::Zero(model.num_dofs());
    std::map<int, double> fixed;
    for (int a = 0; a < 8; ++a) {
      const int n = mesh.bricks(0, a);
      const double sz = (a & 4) ? 0.5 : -0.5;
      if (a & 1)  // int N_a sigma_xx dA = sign (M / I) (Ly / 2) (Lz^2 / 12): +-M/2 here
        f(3 * n) = (sz > 0 ? 1 : -1) * (M / I) * (L(1) / 2) * (L(2) * L(2) / 12);
      else
        for (int r = 0; r < 3; ++r) fixed[3 * n + r] = 0.0;
    }
    const mss::StaticResult res = mss::solve_static(model, f, fixed);
    // theta from the end face's x displacements: u_x = theta (z - zc) at x = L.
    double top = 0, bottom = 0;
    for (int a : {1, 3, 5, 7})
      ((a & 4) ? top : bottom) += res.displacements(mesh.bricks(0, a), 0) / 2;
    return (top - bottom) / L(2);
  }
};
}  // namespace

// The incompatible-mode brick contains the bending field, so one brick gives the exact end
// rotation M L / (E I); mss-mc has its stiffness at small strain and must too, over either spring
// brick (measured error 9e-11: geometric nonlinearity and round-off at this load; asserted
// 1e-5). The spring bricks alone are not: measured theta / theta_exact = 0.475 for springs-volume
// (too stiff: its face diagonals resist the parasitic shear of the linear interpolant) and 1.91
// for Baudet (too soft: its one brick's shear stiffness comes from the corrective forces and four
// inner diagonals only).
TEST(ModeCorrectedModel, OneBrickPureBendingGivesTheExactEndRotation) {
  const OneBrickBending b;
  const mesh::Material mat{b.E, 0.0, 1.0};
  const double exact = b.M * b.L(0) / (b.E * b.I);
  for (McBase base : {McBase::springs_volume, McBase::baudet}) {
    ModeCorrectedOptions o;
    o.base = base;
    ModeCorrectedModel mc(b.mesh, mat, o);
    const double r = b.end_rotation(mc) / exact;
    std::printf("mss-mc over %s: end rotation / exact - 1 = %.3g\n", kMcBases.name(base),
                r - 1);
    EXPECT_NEAR(r, 1.0, 1e-5) << std::string(kMcBases.name(base));
  }
  auto sv = mss::make_springs_volume_model(b.mesh, mat);
  auto baudet = mss::make_model(b.mesh, mat);
  const double r_sv = b.end_rotation(*sv) / exact, r_b = b.end_rotation(*baudet) / exact;
  std::printf("end rotation / exact: mss-mc 1, springs-volume %.4f, baudet %.4f\n", r_sv, r_b);
  EXPECT_GT(std::abs(r_sv - 1), 0.1);
  EXPECT_GT(std::abs(r_b - 1), 0.1);
}

TEST(ModeCorrectedModel, RefusesANonBoxBrickAndAnInvertedOne) {
  mesh::HexMesh m = mss::testing::block(2, 1, 1, Eigen::Vector3d::Ones());
  m.nodes(m.bricks(1, 7), 1) += 0.2;  // brick 1's corner 7 moved off its box
  try {
    ModeCorrectedModel model(m, kSteelish);
    FAIL() << "a non-box brick was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 1 is not an axis-aligned box"), std::string::npos)
        << e.what();
  }
  const mesh::HexMesh ok = mss::testing::block(2, 1, 1, Eigen::Vector3d::Ones());
  const ModeCorrectedModel model(ok, kSteelish);
  Eigen::VectorXd x = model.rest_positions();
  for (int a = 0; a < 8; ++a) x(3 * ok.bricks(1, a)) = 1.0 + (1.0 - ok.nodes(ok.bricks(1, a), 0));
  EXPECT_THROW(model.correction_forces(x), SolverError);  // brick 1 mirrored in x: inverted
  EXPECT_THROW(kMcBases.parse("q1i"), InputError);
}

// On a cantilever (8 x 2 x 2 unit cubes, tip load) mss-mc's nodal displacements are fem-q1i's up
// to geometric nonlinearity: the difference, relative to max |u|, is linear in the load (halves
// when the load halves) and below 1e-3. Measured: 9.49e-5 and 4.75e-5 of max |u| at tip forces
// 0.01 and 0.005 N (max |u| = 1.6e-4 and 8.2e-5 of the length).
TEST(ModeCorrectedModel, CantileverEqualsIncompatibleModesUpToGeometricNonlinearity) {
  std::vector<double> rel;
  for (double load : {0.01, 0.005}) {
    const mesh::Problem p = mss::testing::cantilever(8, 2, 2, load);
    ModeCorrectedModel mc(p.mesh, p.material);
    LinearBrickModel q1i(p.mesh, p.material, BrickFormulation::q1i);
    const Eigen::MatrixX3d u_mc = solve_with_force_model(mc, p, 1).u;
    const Eigen::MatrixX3d u_q = solve_with_force_model(q1i, p, 1).u;
    const double umax = u_q.rowwise().norm().maxCoeff();
    rel.push_back((u_mc - u_q).rowwise().norm().maxCoeff() / umax);
    std::printf("tip force %g N: max |u| = %.4g m (%.2g of the length), mss-mc vs fem-q1i %.3g\n",
                load, umax, umax / 8, rel.back());
  }
  EXPECT_LT(rel[0], 1e-3);
  EXPECT_NEAR(rel[0] / rel[1], 2.0, 0.1);
}

// Bricks of one colour share no node, so the forces are added without conflicts and each node
// sums its bricks' shares in colour order: bitwise the same for any thread count. A lattice
// takes 8 colours.
TEST(ModeCorrectedModel, ForcesAreBitwiseIndependentOfTheThreadCount) {
  const mesh::HexMesh m = mss::testing::block(6, 5, 4, Eigen::Vector3d(0.5, 0.4, 0.6));
  const ModeCorrectedModel model(m, kSteelish);
  Eigen::VectorXd x = model.rest_positions();
  for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += 0.01 * std::sin(0.7 * static_cast<double>(i));
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::VectorXd f1 = model.correction_forces(x);
  omp_set_num_threads(3);
  const Eigen::VectorXd f3 = model.correction_forces(x);
  omp_set_num_threads(threads);
  EXPECT_EQ((f1 - f3).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(f1.norm(), 0.0);
}
