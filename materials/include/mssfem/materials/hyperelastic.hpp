#pragma once
// Isotropic hyperelastic laws in the terms of docs/finite_strain.md, from Young's modulus E and
// Poisson's ratio nu through the Lame constants lambda = E nu / ((1 + nu)(1 - 2 nu)),
// mu = E / (2 (1 + nu)). Total Lagrangian: F = I + Grad u (reference gradient), first
// Piola-Kirchhoff stress P = dW/dF (Pa), tangent A = dP/dF (Pa), all in the reference
// configuration. Both laws reduce to linear elasticity with (E, nu) at small strain.
//
//  - svk:          St. Venant-Kirchhoff, W = lambda/2 (tr E)^2 + mu E:E, E = (F^T F - I)/2,
//                  S = lambda tr(E) I + 2 mu E, P = F S. Defined for any F (also J <= 0).
//  - neo_hookean:  compressible neo-Hookean, W = mu/2 (I1 - 3) - mu ln J + lambda/2 (ln J)^2,
//                  P = mu (F - F^-T) + lambda ln J F^-T. Defined for J = det F > 0 only.
//  - decoupled_neo_hookean: the isochoric/volumetric split of Miehe (1994) used by the deal.II
//                  code gallery's finite-strain Cook membrane, W = mu/2 (J^-2/3 I1 - 3)
//                  + kappa/4 (J^2 - 1 - 2 ln J), kappa = lambda + 2 mu / 3. J > 0 only.
#include <Eigen/Core>
#include <string>

#include "mssfem/mesh/material.hpp"

namespace mssfem::materials {

enum class HyperelasticLaw { svk, neo_hookean, decoupled_neo_hookean };

/// "svk" | "neo-hookean" | "decoupled-neo-hookean".
const char* law_name(HyperelasticLaw law);
/// Inverse of law_name; InputError naming the accepted names otherwise.
HyperelasticLaw parse_law(const std::string& name);

struct Lame {
  double lambda = 0;  ///< Pa
  double mu = 0;      ///< Pa
};
/// Lame constants of the material (mesh::Material::lambda, mu) after
/// mesh::validate_elastic(m, who) (InputError naming who, the parameter and its limit).
Lame lame(const mesh::Material& m, const std::string& who = "material");

using Matrix3 = Eigen::Matrix3d;
/// A(3 i + J, 3 k + L) = dP_iJ / dF_kL, Pa (major symmetric: A = A^T).
using Tangent = Eigen::Matrix<double, 9, 9>;

/// Strain energy density W(F), J/m^3 (the neo-Hookean laws: +inf for det F <= 0).
double strain_energy_density(HyperelasticLaw law, const Lame& c, const Matrix3& F);
/// First Piola-Kirchhoff stress P(F), Pa. The neo-Hookean laws require det F > 0 (caller checks).
Matrix3 first_piola(HyperelasticLaw law, const Lame& c, const Matrix3& F);
/// dP/dF at F (layout of Tangent). The neo-Hookean laws require det F > 0.
Tangent first_piola_tangent(HyperelasticLaw law, const Lame& c, const Matrix3& F);

/// Uniaxial stress along x: the lateral stretch lambda_2 at which P_yy = P_zz = 0 for the axial
/// stretch `stretch` (> 0), and the nominal (first Piola) stress P_xx there, Pa. SVK in closed
/// form (lambda_2^2 = 1 - nu (stretch^2 - 1), P_xx = E stretch (stretch^2 - 1) / 2); the
/// neo-Hookean laws by a safeguarded scalar Newton iteration on P_yy(lambda_2) = 0 to machine
/// precision. InputError when no lateral stretch exists (SVK: stretch^2 >= 1 + 1/nu).
struct UniaxialState {
  double lateral_stretch = 1;
  double nominal_stress = 0;
};
UniaxialState uniaxial_stress(HyperelasticLaw law, double E, double nu, double stretch);

}  // namespace mssfem::materials
