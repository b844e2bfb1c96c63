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
  switch (law) {
    case HyperelasticLaw::svk: return "svk";
    case HyperelasticLaw::neo_hookean: return "neo-hookean";
    case HyperelasticLaw::decoupled_neo_hookean: return "decoupled-neo-hookean";
  }
  return "?";
}

HyperelasticLaw parse_law(const std::string& name) {
  if (name == "svk") return HyperelasticLaw::svk;
  if (name == "neo-hookean") return HyperelasticLaw::neo_hookean;
  if (name == "decoupled-neo-hookean") return HyperelasticLaw::decoupled_neo_hookean;
  throw InputError("hyperelastic law '" + name +
                   "' is not one of svk, neo-hookean, decoupled-neo-hookean");
}

Lame lame(const mesh::Material& m, const std::string& who) {
  mesh::validate_elastic(m, who);
  return {m.lambda(), m.mu()};
}

double strain_energy_density(HyperelasticLaw law, const Lame& c, const Matrix3& F) {
  if (law == HyperelasticLaw::svk) {
    const Matrix3 E = 0.5 * (F.transpose() * F - Matrix3::Identity());  // eq. (1)
    const double tr = E.trace();
    return 0.5 * c.lambda * tr * tr + c.mu * (E.array() * E.array()).sum();
  }
  const double J = F.determinant();
  if (!(J > 0)) return std::numeric_limits<double>::infinity();
  const double I1 = (F.array() * F.array()).sum();
  if (law == HyperelasticLaw::decoupled_neo_hookean) {  // eq. (9)
    const double kappa = c.lambda + 2 * c.mu / 3;
    return 0.5 * c.mu * (std::pow(J, -2.0 / 3) * I1 - 3) +
           0.25 * kappa * (J * J - 1 - 2 * std::log(J));
  }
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
  const double J = F.determinant();
  if (law == HyperelasticLaw::decoupled_neo_hookean) {  // eq. (10)
    const double kappa = c.lambda + 2 * c.mu / 3, a = std::pow(J, -2.0 / 3);
    const double I1 = (F.array() * F.array()).sum();
    return c.mu * a * (F - I1 / 3 * Finv_T) + 0.5 * kappa * (J * J - 1) * Finv_T;
  }
  return c.mu * (F - Finv_T) + c.lambda * std::log(J) * Finv_T;  // eq. (5)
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
  const Matrix3 Fi = F.inverse();
  if (law == HyperelasticLaw::decoupled_neo_hookean) {
    // eq. (11): with a = J^-2/3, G = F^-T, kappa = lambda + 2 mu / 3,
    // A = mu a [d_ik d_JL - 2/3 (F_iJ G_kL + G_iJ F_kL) + 2/9 I1 G_iJ G_kL + 1/3 I1 Fi_Jk Fi_Li]
    //   + kappa J^2 G_iJ G_kL - kappa/2 (J^2 - 1) Fi_Jk Fi_Li
    const double J = F.determinant(), a = std::pow(J, -2.0 / 3);
    const double kappa = c.lambda + 2 * c.mu / 3, I1 = (F.array() * F.array()).sum();
    const Matrix3 G = Fi.transpose();
    for (int i = 0; i < 3; ++i)
      for (int J_ = 0; J_ < 3; ++J_)
        for (int k = 0; k < 3; ++k)
          for (int L = 0; L < 3; ++L)
            A(3 * i + J_, 3 * k + L) =
                c.mu * a *
                    (d(i, k) * d(J_, L) - 2.0 / 3 * (F(i, J_) * G(k, L) + G(i, J_) * F(k, L)) +
                     2.0 / 9 * I1 * G(i, J_) * G(k, L) + I1 / 3 * Fi(J_, k) * Fi(L, i)) +
                kappa * J * J * G(i, J_) * G(k, L) - 0.5 * kappa * (J * J - 1) * Fi(J_, k) * Fi(L, i);
    return A;
  }
  // eq. (6): A_iJkL = mu delta_ik delta_JL + (mu - lambda ln J) Fi_Jk Fi_Li + lambda Fi_Ji Fi_Lk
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
  const Lame c = lame(mesh::Material{E, nu});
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
  // P_yy(diag(stretch, l, l)) = 0 by Newton on l, dP_yy/dl = A_yy,yy + A_yy,zz, each step
  // halved while |P_yy| does not decrease or l leaves (0, inf).
  auto F_of = [&](double l) { return Matrix3(Eigen::Vector3d(stretch, l, l).asDiagonal()); };
  double l = 1;
  bool converged = false;
  for (int it = 0; it < 100 && !converged; ++it) {
    const double g = first_piola(law, c, F_of(l))(1, 1);
    if (std::abs(g) <= 1e-14 * (c.mu + std::abs(c.lambda))) {
      converged = true;
      break;
    }
    const Tangent A = first_piola_tangent(law, c, F_of(l));
    double step = -g / (A(4, 4) + A(4, 8));
    auto g_at = [&](double x) {
      return x > 0 ? std::abs(first_piola(law, c, F_of(x))(1, 1))
                   : std::numeric_limits<double>::infinity();
    };
    while (!(g_at(l + step) < std::abs(g)) && std::abs(step) > 1e-300) step /= 2;
    if (std::abs(step) <= 1e-300) break;
    l += step;
  }
  if (!converged || !std::isfinite(l))
    throw InputError(std::string(law_name(law)) + ": no uniaxial state found at stretch " +
                     std::to_string(stretch));
  s.lateral_stretch = l;
  s.nominal_stress = first_piola(law, c, F_of(l))(0, 0);
  return s;
}

}  // namespace mssfem::materials
