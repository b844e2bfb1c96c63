// The explicit integrators' kick-drift-kick step on flat 3N vectors (explicit_scheme.hpp).
#include "dynamics/explicit_scheme.hpp"

#include <utility>

namespace mssfem::mss::detail {

ExplicitScheme::ExplicitScheme(MovingBody& body, const DynamicsOptions& opt)
    : TimeIntegrator(body), steps_(opt.steps) {
  a_ = body_.accel(x_, v_, body_.load(), &F_);
  lattice_setup(opt);
}

void ExplicitScheme::step(int n, double t1) {
  if (n >= 2 && lattice_) {
    if (n == 2) {
      lattice_begin();
      lattice_pass(1);
    }
    lattice_after(n - 1);
    if (n < steps_) {
      lattice_pass(n);
    } else {
      lattice_final();
    }
    return;
  }
  flat_step(t1);
}

void ExplicitScheme::flat_step(double t1) {
  const double dt = body_.dt();
  const Eigen::VectorXd xo = x_;
  const Eigen::VectorXd& f1 = body_.load_at(t1);
  Eigen::VectorXd vh = drift_velocity(v_, a_, dt);
  x_ += dt * vh;
  body_.impose(x_, t1);
  for (int d : body_.fixed()) vh(d) = (x_(d) - xo(d)) / dt;
  Eigen::VectorXd F1;
  a_ = body_.accel(x_, vh, f1, &F1);
  // Work of the drive over the step: the reactions (-F at the driven DOFs, midpoint) . dx.
  if (body_.moving()) drive_work_ += body_.reaction_work(-0.5 * (F_ + F1), x_ - xo);
  if (body_.damped()) dissipated_ += dt * vh.dot(body_.damping(vh));
  v_ = end_velocity(vh, a_, dt);
  for (int d : body_.fixed()) v_(d) = vh(d);
  vh_ = std::move(vh);
  F_ = std::move(F1);
  body_.advance_load();
}

IntegratorReport ExplicitScheme::report() const {
  IntegratorReport r;
  r.lattice_stepper = lattice_ != nullptr;
  return r;
}

}  // namespace mssfem::mss::detail
