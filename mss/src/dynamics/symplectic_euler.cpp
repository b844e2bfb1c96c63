// Symplectic (semi-implicit) Euler: v1 = v + dt a(x, v), x1 = x + dt v1. Explicit, first order,
// symplectic for undamped motion; stable for dt below 2 / omega_max.
#include "dynamics/explicit_scheme.hpp"

namespace mssfem::mss::detail {
namespace {

class SymplecticEuler final : public ExplicitScheme {
 public:
  using ExplicitScheme::ExplicitScheme;

 private:
  Eigen::VectorXd drift_velocity(const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                                 double dt) const override {
    return v + dt * a;
  }
  Eigen::VectorXd end_velocity(const Eigen::VectorXd& vh, const Eigen::VectorXd&,
                               double) const override {
    return vh;
  }
  Eigen::VectorXd mid_velocity(const Eigen::VectorXd& w, const Eigen::VectorXd&) const override {
    return w;
  }
};

}  // namespace

std::unique_ptr<TimeIntegrator> make_symplectic_euler(MovingBody& body,
                                                      const DynamicsOptions& opt) {
  return std::make_unique<SymplecticEuler>(body, opt);
}

}  // namespace mssfem::mss::detail
