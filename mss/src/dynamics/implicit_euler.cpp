// Implicit (backward) Euler: M (x1 - x - dt v) / dt^2 = f(x1) + f_ext(t1) - C v1, v1 = (x1 - x) /
// dt, solved by Newton per step (implicit_newton.hpp). Unconditionally stable, first order; it
// damps the motion numerically (most at high frequencies), which settles driven bodies.
#include <utility>

#include "dynamics/implicit_newton.hpp"
#include "dynamics/time_integrator.hpp"

namespace mssfem::mss::detail {
namespace {

class ImplicitEuler final : public TimeIntegrator {
 public:
  ImplicitEuler(MovingBody& body, const DynamicsOptions& opt)
      : TimeIntegrator(body), newton_(body, newton_options(body, opt)) {}

  void step(int n, double t1) override {
    const Eigen::VectorXd xo = x_, vo = v_;
    const Eigen::VectorXd& f1 = body_.load_at(t1);
    // The driven DOFs at X + u_D(t1); R there is their reaction.
    const Eigen::VectorXd R = newton_.solve(x_, xo, vo, f1, t1, step_at(n, t1));
    step_newton_ = newton_.step_iterations();
    if (body_.moving()) drive_work_ += body_.reaction_work(R, x_ - xo);
    v_ = (x_ - xo) / body_.dt();
    if (body_.damped()) dissipated_ += body_.dt() * v_.dot(body_.damping(v_));
    for (int d : body_.held()) v_(d) = 0;
    body_.advance_load();
  }

  IntegratorReport report() const override { return newton_.report(); }

 private:
  ImplicitNewton newton_;
};

}  // namespace

std::unique_ptr<TimeIntegrator> make_implicit_euler(MovingBody& body, const DynamicsOptions& opt) {
  return std::make_unique<ImplicitEuler>(body, opt);
}

}  // namespace mssfem::mss::detail
