// Velocity Verlet: vh = v + dt a / 2, x1 = x + dt vh, v1 = vh + dt a(x1, vh) / 2. Explicit,
// second order, symplectic for undamped motion (a bounded energy error, no drift); stable for dt
// below 2 / omega_max. On a brick lattice the steps after the first are ExplicitStepper passes
// in leapfrog form (explicit_lattice.cpp).
#include "dynamics/explicit_scheme.hpp"

namespace mssfem::mss::detail {
namespace {

class VelocityVerlet final : public ExplicitScheme {
 public:
  using ExplicitScheme::ExplicitScheme;

 private:
  Eigen::VectorXd drift_velocity(const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                                 double dt) const override {
    return v + 0.5 * dt * a;
  }
  Eigen::VectorXd end_velocity(const Eigen::VectorXd& vh, const Eigen::VectorXd& a1,
                               double dt) const override {
    return vh + 0.5 * dt * a1;
  }
  /// vh_{n-1/2} + dt a_n / 2 = (vh_{n-1/2} + vh_{n+1/2}) / 2.
  Eigen::VectorXd mid_velocity(const Eigen::VectorXd& w, const Eigen::VectorXd& wn) const override {
    return 0.5 * (w + wn);
  }
};

}  // namespace

std::unique_ptr<TimeIntegrator> make_velocity_verlet(MovingBody& body, const DynamicsOptions& opt) {
  return std::make_unique<VelocityVerlet>(body, opt);
}

}  // namespace mssfem::mss::detail
