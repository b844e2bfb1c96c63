// Newmark average acceleration (trapezoidal rule, beta = 1/4, gamma = 1/2):
//   x1 = x + dt v + dt^2 (a + a1) / 4,  v1 = v + dt (a + a1) / 2,
//   M a1 = f(x1) + f_ext(t1) - C v1,
// solved by Newton per step (implicit_newton.hpp). Unconditionally stable, second order, free of
// numerical damping: it conserves the energy of a linear undamped system exactly. For held
// driven DOFs only (a moving drive's acceleration is not part of the scheme).
#include <utility>

#include "dynamics/implicit_newton.hpp"
#include "dynamics/time_integrator.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::mss::detail {
namespace {

class Newmark final : public TimeIntegrator {
 public:
  Newmark(MovingBody& body, const DynamicsOptions& opt)
      : TimeIntegrator(body),
        newton_(body, newton_options(body, opt)),
        a_(body.accel(x_, v_, body.load())) {}

  void step(int n, double t1) override {
    const double dt = body_.dt();
    const Eigen::VectorXd xo = x_, vo = v_, ao = a_;
    const Eigen::VectorXd& f1 = body_.load_at(t1);
    newton_.solve(x_, xo, vo, f1, t1, step_at(n, t1), &ao);
    step_newton_ = newton_.step_iterations();
    a_ = fixed_zero(4 * (x_ - xo - dt * vo) / (dt * dt) - ao);
    v_ = fixed_zero(vo + 0.5 * dt * (ao + a_));
    // The trapezoidal rule's damping work: dt vm . C vm, vm = (v + v1) / 2 = (x1 - x) / dt.
    if (body_.damped()) {
      const Eigen::VectorXd vm = (x_ - xo) / dt;
      dissipated_ += dt * vm.dot(body_.damping(vm));
    }
    body_.advance_load();
  }

  IntegratorReport report() const override { return newton_.report(); }

 private:
  Eigen::VectorXd fixed_zero(Eigen::VectorXd a) const {
    for (int d : body_.fixed()) a(d) = 0;
    return a;
  }
  ImplicitNewton newton_;
  Eigen::VectorXd a_;  // the acceleration at the state
};

}  // namespace

std::unique_ptr<TimeIntegrator> make_newmark(MovingBody& body, const DynamicsOptions& opt) {
  if (body.moving())
    throw InputError(
        "simulate: integrator newmark is not available for moving driven DOFs (u_D(t)); use "
        "velocity_verlet or implicit_euler");
  return std::make_unique<Newmark>(body, opt);
}

}  // namespace mssfem::mss::detail
