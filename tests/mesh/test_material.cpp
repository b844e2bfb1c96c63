// The one material (mesh/material.hpp): its elastic constants satisfy the identities of
// isotropic elasticity, and its checks refuse every value outside the ranges, naming the owner,
// the parameter and the limit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/material.hpp"

namespace mssfem::mesh {
namespace {

std::string error_of(const Material& m, const std::string& who) {
  try {
    validate(m, who);
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

TEST(Material, ElasticConstantsSatisfyTheIsotropicIdentities) {
  // Each identity is a few operations of round-off apart: 1e-14 relative.
  for (double nu : {-0.9, -0.25, 0.0, 0.3, 0.45, 0.4999}) {
    const Material m{2.5e3, nu, 1.0};
    const double l = m.lambda(), mu = m.mu(), K = m.bulk_modulus();
    EXPECT_NEAR(mu, m.E / (2 * (1 + nu)), 1e-14 * mu) << nu;
    EXPECT_NEAR(K, l + 2 * mu / 3, 1e-12 * K) << nu;                        // K = lambda + 2/3 mu
    EXPECT_NEAR(mu * (3 * l + 2 * mu) / (l + mu), m.E, 1e-12 * m.E) << nu;  // E from Lame
    EXPECT_NEAR(l / (2 * (l + mu)), nu, 1e-12) << nu;                       // nu from Lame
    // Plane stress: lambda* = 2 mu lambda / (lambda + 2 mu).
    EXPECT_NEAR(m.plane_stress_lambda(), 2 * mu * l / (l + 2 * mu),
                1e-12 * std::abs(m.plane_stress_lambda()) + 1e-12)
        << nu;
  }
  // The incompressible limit: K and lambda grow without bound, mu stays E / 3.
  const Material near{3.0, 0.5 - 1e-9};
  EXPECT_GT(near.bulk_modulus(), 1e8);
  EXPECT_NEAR(near.mu(), 1.0, 1e-8);
}

TEST(Material, ChecksNameTheOwnerTheParameterAndTheLimit) {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(error_of({1.0, 0.3, 0.0}, "x"), "");  // rho = 0 is admissible (statics)
  EXPECT_EQ(error_of({1.0, -0.999, 2.0}, "x"), "");
  for (double E : {0.0, -1.0, inf, nan}) {
    const std::string w = error_of({E, 0.3, 1.0}, "brick_stiffness");
    EXPECT_EQ(w.rfind("brick_stiffness: Young's modulus E = ", 0), 0u) << w;
    EXPECT_NE(w.find("must be > 0 and finite"), std::string::npos) << w;
  }
  for (double nu : {0.5, 0.7, -1.0, -1.5, nan, inf}) {
    const std::string w = error_of({1.0, nu, 1.0}, "material");
    EXPECT_EQ(w.rfind("material: Poisson's ratio nu = ", 0), 0u) << w;
    EXPECT_NE(w.find("-1 < nu < 0.5"), std::string::npos) << w;
  }
  for (double rho : {-1e-9, inf, nan}) {
    const std::string w = error_of({1.0, 0.3, rho}, "material");
    EXPECT_NE(w.find("density rho = "), std::string::npos) << w;
    EXPECT_NE(w.find("must be >= 0 and finite"), std::string::npos) << w;
  }
  // E is checked before nu, nu before rho; validate_elastic ignores rho.
  EXPECT_NE(error_of({-1.0, 0.5, -1.0}, "m").find("Young's modulus"), std::string::npos);
  EXPECT_NE(error_of({1.0, 0.5, -1.0}, "m").find("Poisson's ratio"), std::string::npos);
  EXPECT_NO_THROW(validate_elastic(Material{1.0, 0.3, -1.0}));
  EXPECT_THROW(validate_density(-1.0), InputError);
}

}  // namespace
}  // namespace mssfem::mesh
