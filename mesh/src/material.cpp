// The material's admissible ranges (material.hpp).
#include "mssfem/mesh/material.hpp"

#include <cmath>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mesh {

void validate_elastic(const Material& m, const std::string& who) {
  std::ostringstream msg;
  if (!(m.E > 0.0) || !std::isfinite(m.E)) {
    msg << who << ": Young's modulus E = " << m.E << " Pa (must be > 0 and finite)";
    throw InputError(msg.str());
  }
  if (!(m.nu > -1.0 && m.nu < 0.5)) {
    msg << who << ": Poisson's ratio nu = " << m.nu
        << " (must satisfy -1 < nu < 0.5; 0.5 is incompressible and has no finite lambda)";
    throw InputError(msg.str());
  }
}

void validate_density(double rho, const std::string& who) {
  if (!(rho >= 0.0) || !std::isfinite(rho)) {
    std::ostringstream msg;
    msg << who << ": density rho = " << rho << " kg/m^3 (must be >= 0 and finite)";
    throw InputError(msg.str());
  }
}

void validate(const Material& m, const std::string& who) {
  validate_elastic(m, who);
  validate_density(m.rho, who);
}

}  // namespace mssfem::mesh
