#pragma once
// The isotropic linear-elastic material (model.md section 1): Young's modulus, Poisson's ratio
// and density, their admissible ranges, and the elastic constants every model derives from them.
// Each model checks its material here first; its own limits (e.g. Baudet's eq. (10) bound on nu
// from a brick's aspect ratio) come after.
#include <string>

namespace mssfem::mesh {

/// Isotropic linear-elastic material. Admissible: E > 0 and finite, -1 < nu < 0.5 (nu = 0.5 is
/// incompressible and has no finite lambda), rho >= 0 and finite.
struct Material {
  double E = 1.0;    ///< Young's modulus, Pa
  double nu = 0.3;   ///< Poisson's ratio, dimensionless
  double rho = 0.0;  ///< density, kg/m^3

  /// Lame's first parameter lambda = E nu / ((1 + nu)(1 - 2 nu)), Pa.
  double lambda() const { return E * nu / ((1 + nu) * (1 - 2 * nu)); }
  /// Lame's second parameter, the shear modulus mu = G = E / (2 (1 + nu)), Pa.
  double mu() const { return E / (2 * (1 + nu)); }
  /// The bulk modulus K = E / (3 (1 - 2 nu)) = lambda + 2 mu / 3, Pa.
  double bulk_modulus() const { return E / (3 * (1 - 2 * nu)); }
  /// lambda of plane stress, E nu / (1 - nu^2), Pa (2D models; mu is unchanged).
  double plane_stress_lambda() const { return E * nu / (1 - nu * nu); }
};

/// Throws InputError for the first of E, nu, rho outside its range, naming `who` (the material's
/// owner, e.g. "material" or a function), the parameter, its value and the limit:
/// "<who>: Young's modulus E = ... Pa (must be > 0 and finite)", "<who>: Poisson's ratio nu =
/// ... (must satisfy -1 < nu < 0.5; ...)", "<who>: density rho = ... kg/m^3 (must be >= 0 and
/// finite)".
void validate(const Material& m, const std::string& who = "material");
/// The E and nu checks of validate (for a model or function that takes no density).
void validate_elastic(const Material& m, const std::string& who = "material");
/// The rho check of validate.
void validate_density(double rho, const std::string& who = "material");

}  // namespace mssfem::mesh
