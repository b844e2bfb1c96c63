// The laws of hyperelastic.hpp: W, P and dP/dF of St. Venant-Kirchhoff and compressible
// neo-Hookean (docs/finite_strain.md, eqs. (1)-(6)).
#include "mssfem/materials/hyperelastic.hpp"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::materials {

const char* law_name(HyperelasticLaw law) {
  return law == HyperelasticLaw::svk ? "svk" : "neo-hookean";
}

HyperelasticLaw parse_law(const std::string& name) {
  if (name == "svk") return HyperelasticLaw::svk;
  if (name == "neo-hookean") return HyperelasticLaw::neo_hookean;
  throw InputError("hyperelastic law '" + name + "' is not one of svk, neo-hookean");
}

Lame lame(double E, double nu) {
  if (!(E > 0) || !std::isfinite(E))
    throw InputError("Young's modulus E = " + std::to_string(E) + " must be finite and > 0");
  if (!(nu > -1 && nu < 0.5))
    throw InputError("Poisson's ratio nu = " + std::to_string(nu) + " must be in (-1, 0.5)");
  return {E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))};
}

double strain_energy_density(HyperelasticLaw law, const Lame& c, const Matrix3& F) {
  if (law == HyperelasticLaw::svk) {
    const Matrix3 E = 0.5 * (F.transpose() * F - Matrix3::Identity());  // eq. (1)
    const double tr = E.trace();
    return 0.5 * c.lambda * tr * tr + c.mu * (E.array() * E.array()).sum();
  }
  const double J = F.determinant();
  if (!(J > 0)) return std::numeric_limits<double>::infinity();
  const double lnJ = std::log(J);  // eq. (4)
  return 0.5 * c.mu * ((F.array() * F.array()).sum() - 3) - c.mu * lnJ + 0.5 * c.lambda * lnJ * lnJ;
}

Matrix3 first_piola(HyperelasticLaw law, const Lame& c, const Matrix3& F) {
  if (law == HyperelasticLaw::svk) {
    const Matrix3 E = 0.5 * (F.transpose() * F - Matrix3::Identity());
    const Matrix3 S = c.lambda * E.trace() * Matrix3::Identity() + 2 * c.mu * E;  // eq. (2)
    return F * S;
  }
  const Matrix3 Finv_T = F.inverse().transpose();
  return c.mu * (F - Finv_T) + c.lambda * std::log(F.determinant()) * Finv_T;  // eq. (5)
}

Tangent first_piola_tangent(HyperelasticLaw law, const Lame& c, const Matrix3& F) {
  Tangent A;
  auto d = [](int a, int b) { return a == b ? 1.0 : 0.0; };
  if (law == HyperelasticLaw::svk) {
    // eq. (3): A_iJkL = delta_ik S_JL + lambda F_iJ F_kL + mu F_iL F_kJ + mu delta_JL (F F^T)_ik
    const Matrix3 E = 0.5 * (F.transpose() * F - Matrix3::Identity());
    const Matrix3 S = c.lambda * E.trace() * Matrix3::Identity() + 2 * c.mu * E;
    const Matrix3 b = F * F.transpose();
    for (int i = 0; i < 3; ++i)
      for (int J = 0; J < 3; ++J)
        for (int k = 0; k < 3; ++k)
          for (int L = 0; L < 3; ++L)
            A(3 * i + J, 3 * k + L) = d(i, k) * S(J, L) + c.lambda * F(i, J) * F(k, L) +
                                      c.mu * F(i, L) * F(k, J) + c.mu * d(J, L) * b(i, k);
    return A;
  }
  // eq. (6): A_iJkL = mu delta_ik delta_JL + (mu - lambda ln J) Fi_Jk Fi_Li + lambda Fi_Ji Fi_Lk
  const Matrix3 Fi = F.inverse();
  const double m = c.mu - c.lambda * std::log(F.determinant());
  for (int i = 0; i < 3; ++i)
    for (int J = 0; J < 3; ++J)
      for (int k = 0; k < 3; ++k)
        for (int L = 0; L < 3; ++L)
          A(3 * i + J, 3 * k + L) =
              c.mu * d(i, k) * d(J, L) + m * Fi(J, k) * Fi(L, i) + c.lambda * Fi(J, i) * Fi(L, k);
  return A;
}

UniaxialState uniaxial_stress(HyperelasticLaw law, double E, double nu, double stretch) {
  const Lame c = lame(E, nu);
  if (!(stretch > 0) || !std::isfinite(stretch))
    throw InputError("uniaxial stretch " + std::to_string(stretch) + " must be finite and > 0");
  UniaxialState s;
  if (law == HyperelasticLaw::svk) {
    // S_yy = lambda tr E + 2 mu E_yy = 0  =>  E_yy = -nu E_xx, and S_xx = E E_xx.
    const double l2sq = 1 - nu * (stretch * stretch - 1);
    if (!(l2sq > 0)) {
      std::ostringstream m;
      m << "svk: no uniaxial state at stretch " << stretch << " for nu = " << nu
        << " (the lateral stretch squared 1 - nu (stretch^2 - 1) = " << l2sq << " is <= 0)";
      throw InputError(m.str());
    }
    s.lateral_stretch = std::sqrt(l2sq);
    s.nominal_stress = E * stretch * (stretch * stretch - 1) / 2;
    return s;
  }
  // P_yy = 0 with x = ln lambda_2: h(x) = mu (e^2x - 1) + lambda (ln stretch + 2 x) = 0 (h is
  // convex; Newton from x = 0 with step halving until |h| decreases).
  const double ls = std::log(stretch);
  auto h = [&](double x) { return c.mu * (std::exp(2 * x) - 1) + c.lambda * (ls + 2 * x); };
  double x = 0;
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    const double hx = h(x), dh = 2 * c.mu * std::exp(2 * x) + 2 * c.lambda;
    if (std::abs(hx) <= 1e-15 * (c.mu + std::abs(c.lambda))) {
      converged = true;
      break;
    }
    double step = dh != 0 ? -hx / dh : -x - 1;
    while (std::abs(h(x + step)) >= std::abs(hx) && std::abs(step) > 1e-300) step /= 2;
    if (std::abs(step) <= 1e-16 * (1 + std::abs(x))) converged = std::abs(hx) < 1e-10 * c.mu;
    x += step;
  }
  if (!converged || !std::isfinite(x))
    throw InputError("neo-hookean: no uniaxial state found at stretch " + std::to_string(stretch));
  const double l2 = std::exp(x), lnJ = ls + 2 * x;
  s.lateral_stretch = l2;
  s.nominal_stress = c.mu * (stretch - 1 / stretch) + c.lambda * lnJ / stretch;
  return s;
}

}  // namespace mssfem::materials
