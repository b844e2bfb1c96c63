// Infinitesimal-strain elastic constants of the Baudet brick (model.md sections 4, 5), the 2D
// rectangle (section 3) and Van Gelder's Table 1 (section 2).
#include <gtest/gtest.h>

#include "mss_test_util.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {
namespace {

using testing::block;
using testing::strains_under;

// Stress level giving strains ~1e-7: geometric nonlinearity is O(strain) ~ 1e-7 relative and
// round-off ~ 1e-16 / 1e-7 = 1e-9, both well below the 1e-6 tolerance.
constexpr double kStrain = 1e-7;
constexpr double kTol = 1e-6;

const double kNus[] = {-0.3, 0.0, 0.1, 0.25, 0.3, 0.45, 0.49};

void check_uniaxial_and_bulk(const mesh::HexMesh& m, double nu) {
  const double E = 1000.0;
  const mesh::Material mat{E, nu, 0.0};
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    s(i) = kStrain * E;
    const Eigen::Vector3d eps = strains_under(m, mat, CorrectiveRule::deformation, s);
    EXPECT_NEAR(s(i) / eps(i) / E, 1.0, kTol) << "E along axis " << i << " nu " << nu;
    for (int j = 0; j < 3; ++j) {
      if (j == i) continue;
      const double nu_sim = -eps(j) / eps(i);
      EXPECT_NEAR(nu_sim, nu, kTol * std::max(1.0, std::abs(nu)))
          << "nu_" << i << j << " at nu " << nu;
    }
  }
  // Bulk modulus K = E / (3 (1 - 2 nu)) under equal normal stress on the three far faces.
  const double p = kStrain * E;
  const Eigen::Vector3d eps =
      strains_under(m, mat, CorrectiveRule::deformation, Eigen::Vector3d::Constant(p));
  const double K_sim = p / eps.sum(), K = E / (3 * (1 - 2 * nu));
  EXPECT_NEAR(K_sim / K, 1.0, kTol) << "K at nu " << nu;
}

TEST(BaudetBrick, CubeReproducesENuK) {
  const auto m = block(1, 1, 1, Eigen::Vector3d::Ones());
  for (double nu : kNus) check_uniaxial_and_bulk(m, nu);
}

TEST(BaudetBrick, Box1x15x2ReproducesENuK) {
  const auto m = block(1, 1, 1, Eigen::Vector3d(1, 1.5, 2));
  for (double nu : kNus) check_uniaxial_and_bulk(m, nu);
}

TEST(BaudetBrick, BlocksReproduceSingleBrickENu) {
  // 2x2x2 and 1x1x3 blocks of unit cubes, nu = 0.3 and 0.45: same E and nu as one brick.
  for (double nu : {0.3, 0.45}) {
    check_uniaxial_and_bulk(block(2, 2, 2, Eigen::Vector3d::Ones()), nu);
    check_uniaxial_and_bulk(block(1, 1, 3, Eigen::Vector3d::Ones()), nu);
  }
}

// Shear modulus under affine shear u_a = gamma X_b (all nodes prescribed): G = tau / gamma with
// tau the reaction along a on the face x_b = L_b, per rest area.
double affine_shear_modulus(const Eigen::Vector3d& L, double nu, int a, int b,
                            CorrectiveRule rule) {
  const auto m = block(1, 1, 1, L);
  ModelOptions mo;
  mo.rule = rule;
  mo.negative_stiffness = NegativeStiffness::allow;
  auto model = make_model(m, mesh::Material{1000.0, nu, 0.0}, mo);
  const double gamma = kStrain;
  Eigen::VectorXd x = model->rest_positions();
  for (int n = 0; n < m.num_nodes(); ++n) x(3 * n + a) += gamma * m.nodes(n, b);
  const Eigen::VectorXd f = model->forces(x);
  double tau = 0;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (std::abs(m.nodes(n, b) - L(b)) < 1e-12) tau -= f(3 * n + a);  // reaction = -internal
  tau /= L((b + 1) % 3 == a ? (b + 2) % 3 : (b + 1) % 3) * L(a);
  return tau / gamma;
}

TEST(BaudetBrick, CubeShearModulusExact) {
  for (double nu : kNus) {
    const double G = 1000.0 / (2 * (1 + nu));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        if (a == b) continue;
        EXPECT_NEAR(
            affine_shear_modulus(Eigen::Vector3d::Ones(), nu, a, b, CorrectiveRule::deformation) /
                G,
            1.0, kTol)
            << "plane " << a << b << " nu " << nu;
      }
  }
}

TEST(BaudetBrick, BoxShearModulusFollowsD3Ln2) {
  const Eigen::Vector3d L(1, 1.5, 2);
  for (double nu : {0.0, 0.3, 0.45}) {
    const double G = 1000.0 / (2 * (1 + nu));
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        if (a == b) continue;
        const int n = 3 - a - b;
        const double expected = L.squaredNorm() / (3 * L(n) * L(n));  // model.md section 5
        EXPECT_NEAR(affine_shear_modulus(L, nu, a, b, CorrectiveRule::deformation) / G, expected,
                    kTol * expected)
            << "plane " << a << b << " nu " << nu;
      }
  }
}

// ---- 2D Baudet rectangle (eq. 3, 4) ----
TEST(BaudetRectangle, ExactENuAtSmallStrain) {
  const double E = 1000.0;
  for (const auto& [lx, ly] : {std::pair{1.0, 1.0}, std::pair{1.0, 1.2}, std::pair{1.3, 1.0}})
    for (double nu : {0.0, 0.2, 1.0 / 3.0, 0.45}) {
      const RectMesh rm = rect_grid(lx, ly, 1, 1);
      for (int i = 0; i < 2; ++i) {
        auto model =
            make_baudet_model_2d(rm, mesh::Material{E, nu, 0.0}, CorrectiveRule::deformation);
        std::map<int, double> bc;
        Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * rm.num_nodes());
        const double size[2] = {lx, ly};
        for (int n = 0; n < 4; ++n) {
          for (int c = 0; c < 2; ++c)
            if (rm.nodes(n, c) == 0) bc[3 * n + c] = 0;
          if (std::abs(rm.nodes(n, i) - size[i]) < 1e-12)
            f(3 * n + i) = kStrain * E * size[1 - i] / 2;
        }
        const StaticResult r = solve_static(*model, f, bc);
        const double ei = r.displacements(3, i) / size[i],
                     ej = r.displacements(3, 1 - i) / size[1 - i];
        EXPECT_NEAR(kStrain * E / ei / E, 1.0, kTol) << lx << "x" << ly << " nu " << nu;
        EXPECT_NEAR(-ej / ei, nu, kTol) << lx << "x" << ly << " nu " << nu;
      }
    }
}

// ---- Van Gelder Table 1 (model.md section 2) ----
TEST(VanGelder, Table1SquareWithCentreNode) {
  Eigen::MatrixX2d nodes(5, 2);
  nodes << 0, 0, 1, 0, 0, 1, 1, 1, 0.5, 0.5;
  Eigen::MatrixX3i tris(4, 3);
  tris << 0, 1, 4, 1, 3, 4, 3, 2, 4, 2, 0, 4;
  const double table[3][3] = {{0.0, 0.75, 0.5}, {0.25, 0.6286, 0.5714}, {0.5, 0.5556, 0.6667}};
  for (double E_vg : {1.0, 100.0, 1000.0})
    for (const auto& row : table) {
      const double nu_vg = row[0];
      // nu_vg = 0.5 makes eq. (1)'s E nu/(1 - nu^2) finite (4/3 E): admissible here, the model
      // is a spring network, not a continuum.
      const SpringSet s = vangelder_springs_2d(nodes, tris, E_vg, nu_vg);
      MassSpringModel model(embed_2d(nodes), s, Eigen::VectorXd::Zero(5), std::nullopt, true);
      const double F = 1e-7 * E_vg;
      Eigen::VectorXd f = Eigen::VectorXd::Zero(15);
      f(3 * 2 + 1) = f(3 * 3 + 1) = F / 2;
      const std::map<int, double> bc = {{1, 0.0}, {4, 0.0}, {12, 0.0}};  // base u_y, centre u_x
      const StaticResult r = solve_static(model, f, bc);
      const double eta = 0.5 * (r.displacements(2, 1) + r.displacements(3, 1));
      const double delta = 0.5 * (r.displacements(2, 0) - r.displacements(3, 0));
      const double E_meas = F / eta, nu_meas = 2 * delta / eta;
      // closed forms: E = 1/2 E_vg (nu_vg - 3)/(nu_vg^2 - nu_vg - 2), nu = 1 / (2 - nu_vg)
      EXPECT_NEAR(E_meas / E_vg, row[1], 5e-5) << "E_vg " << E_vg << " nu_vg " << nu_vg;
      EXPECT_NEAR(nu_meas, row[2], 5e-5) << "E_vg " << E_vg << " nu_vg " << nu_vg;
      EXPECT_NEAR(E_meas / E_vg, 0.5 * (nu_vg - 3) / (nu_vg * nu_vg - nu_vg - 2), 1e-6);
      EXPECT_NEAR(nu_meas, 1 / (2 - nu_vg), 1e-6);
    }
}

}  // namespace
}  // namespace mssfem::mss
