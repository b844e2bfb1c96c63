// The hyperelastic laws against their definitions: P = dW/dF and A = dP/dF by central finite
// differences, objectivity, the small-strain limit and the uniaxial closed forms.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::materials {
namespace {

constexpr HyperelasticLaw kLaws[] = {HyperelasticLaw::svk, HyperelasticLaw::neo_hookean,
                                     HyperelasticLaw::decoupled_neo_hookean};

/// A finite, non-symmetric deformation gradient with det F ~ 1.1 (stretch, shear, rotation).
Matrix3 sample_F() {
  Matrix3 F;
  F << 1.2, 0.15, -0.05, 0.1, 0.9, 0.2, -0.08, 0.05, 1.05;
  return Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix() * F;
}

TEST(Hyperelastic, PiolaIsTheEnergyGradient) {
  // Central differences, step h = 1e-6: truncation O(h^2 |W'''|) ~ 1e-12 E, round-off
  // ~ eps W / h ~ 1e-10 E; tolerance 1e-7 E.
  const Lame c = lame({1000, 0.3});
  const Matrix3 F = sample_F();
  for (auto law : kLaws) {
    const Matrix3 P = first_piola(law, c, F);
    for (int i = 0; i < 3; ++i)
      for (int J = 0; J < 3; ++J) {
        Matrix3 Fp = F, Fm = F;
        Fp(i, J) += 1e-6;
        Fm(i, J) -= 1e-6;
        const double fd =
            (strain_energy_density(law, c, Fp) - strain_energy_density(law, c, Fm)) / 2e-6;
        EXPECT_NEAR(P(i, J), fd, 1e-4) << law_name(law) << " P_" << i << J;
      }
  }
}

TEST(Hyperelastic, TangentIsThePiolaDerivativeAndSymmetric) {
  const Lame c = lame({1000, 0.3});
  const Matrix3 F = sample_F();
  for (auto law : kLaws) {
    const Tangent A = first_piola_tangent(law, c, F);
    EXPECT_LT((A - A.transpose()).norm(), 1e-12 * A.norm()) << law_name(law);
    for (int k = 0; k < 3; ++k)
      for (int L = 0; L < 3; ++L) {
        Matrix3 Fp = F, Fm = F;
        Fp(k, L) += 1e-6;
        Fm(k, L) -= 1e-6;
        const Matrix3 fd = (first_piola(law, c, Fp) - first_piola(law, c, Fm)) / 2e-6;
        for (int i = 0; i < 3; ++i)
          for (int J = 0; J < 3; ++J)
            EXPECT_NEAR(A(3 * i + J, 3 * k + L), fd(i, J), 1e-5) << law_name(law);
      }
  }
}

TEST(Hyperelastic, ObjectiveUnderRotation) {
  // W(QF) = W(F) and P(QF) = Q P(F) for a rotation Q (frame indifference), to round-off.
  const Lame c = lame({1000, 0.3});
  const Matrix3 F = sample_F();
  const Matrix3 Q =
      Eigen::AngleAxisd(std::numbers::pi / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  for (auto law : kLaws) {
    EXPECT_NEAR(strain_energy_density(law, c, Q * F), strain_energy_density(law, c, F), 1e-10);
    EXPECT_LT((first_piola(law, c, Q * F) - Q * first_piola(law, c, F)).norm(), 1e-10);
    // A rigid rotation is stress-free.
    EXPECT_LT(first_piola(law, c, Q).norm(), 1e-12);
    EXPECT_NEAR(strain_energy_density(law, c, Q), 0, 1e-12);
  }
}

TEST(Hyperelastic, SmallStrainLimitIsLinearElasticity) {
  // At F = I both tangents are Hooke's C_iJkL = lambda d_iJ d_kL + mu (d_ik d_JL + d_iL d_Jk).
  const Lame c = lame({1000, 0.3});
  auto d = [](int a, int b) { return a == b ? 1.0 : 0.0; };
  for (auto law : kLaws) {
    const Tangent A = first_piola_tangent(law, c, Matrix3::Identity());
    for (int i = 0; i < 3; ++i)
      for (int J = 0; J < 3; ++J)
        for (int k = 0; k < 3; ++k)
          for (int L = 0; L < 3; ++L)
            EXPECT_NEAR(
                A(3 * i + J, 3 * k + L),
                c.lambda * d(i, J) * d(k, L) + c.mu * (d(i, k) * d(J, L) + d(i, L) * d(J, k)),
                1e-12 * c.lambda)
                << law_name(law);
  }
}

TEST(Hyperelastic, UniaxialStatesAreStressFreeLaterally) {
  // The closed forms: F = diag(s, l2, l2) has P_yy = P_zz = 0 and P_xx = the nominal stress.
  for (auto law : kLaws)
    for (double nu : {0.0, 0.3, 0.45})
      for (double s : {0.85, 1.0, 1.1, 1.2}) {
        const UniaxialState u = uniaxial_stress(law, 1000, nu, s);
        const Matrix3 F = Eigen::Vector3d(s, u.lateral_stretch, u.lateral_stretch).asDiagonal();
        const Matrix3 P = first_piola(law, lame({1000, nu}), F);
        EXPECT_NEAR(P(1, 1), 0, 1e-10) << law_name(law) << " nu " << nu << " s " << s;
        EXPECT_NEAR(P(2, 2), 0, 1e-10);
        EXPECT_NEAR(P(0, 0), u.nominal_stress, 1e-10);
      }
  // SVK at 20 % stretch: P = E s (s^2 - 1) / 2 = 264 for E = 1000, independent of nu.
  EXPECT_NEAR(uniaxial_stress(HyperelasticLaw::svk, 1000, 0.3, 1.2).nominal_stress, 264, 1e-10);
  // Near s = 1 both laws give E (s - 1) to first order.
  for (auto law : kLaws)
    EXPECT_NEAR(uniaxial_stress(law, 1000, 0.3, 1 + 1e-7).nominal_stress, 1e-4, 1e-9);
}

TEST(Hyperelastic, BadInputIsRefused) {
  EXPECT_THROW(lame({-1, 0.3}), InputError);
  EXPECT_THROW(lame({1000, 0.5}), InputError);
  EXPECT_THROW(parse_law("mooney"), InputError);
  EXPECT_EQ(parse_law("neo-hookean"), HyperelasticLaw::neo_hookean);
  EXPECT_EQ(parse_law("decoupled-neo-hookean"), HyperelasticLaw::decoupled_neo_hookean);
  EXPECT_THROW(uniaxial_stress(HyperelasticLaw::svk, 1000, 0.45, 1.9), InputError);
  EXPECT_THROW(uniaxial_stress(HyperelasticLaw::svk, 1000, 0.3, -1), InputError);
}

}  // namespace
}  // namespace mssfem::materials
