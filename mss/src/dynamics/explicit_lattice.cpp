// The explicit integrators on a brick lattice: step 1 as on flat vectors, then every step in one
// structure-of-arrays pass (ExplicitStepper) over springs and bricks. A pass at x_n returns the
// forces and the spring energy there while it moves to x_{n+1}, so step n's state is completed
// by the next pass: its drive work from the forces at x_n, and for velocity Verlet v_n =
// vh_{n-1/2} + dt a_n / 2 from the two half-step velocities (mid_velocity). The last step's
// state takes one more force evaluation.
#include <vector>

#include "dynamics/explicit_scheme.hpp"

namespace mssfem::mss::detail {

void ExplicitScheme::lattice_setup(const DynamicsOptions& opt) {
  auto* msm = dynamic_cast<MassSpringModel*>(&body_.model());
  if (!opt.lattice_stepper || body_.beta() != 0 || !msm || opt.steps < 2) return;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(body_.model().num_dofs());
  auto stepper = std::make_unique<ExplicitStepper>(*msm, body_.rest(), zero, body_.Minv(), zero);
  if (!stepper->structure_of_arrays()) return;
  lattice_ = std::make_unique<Lattice>();
  lattice_->stepper = std::move(stepper);
}

void ExplicitScheme::lattice_begin() {
  Lattice& L = *lattice_;
  const int n = body_.model().num_dofs();
  std::vector<int> every(static_cast<size_t>(n));
  for (int d = 0; d < n; ++d) every[static_cast<size_t>(d)] = d;
  L.w = vh_;  // symplectic Euler: v = vh
  L.stepper->set_dofs(every, x_, L.w);
  L.stepper->set_damping(body_.alpha());
  const auto nf = static_cast<Eigen::Index>(body_.fixed().size());
  const auto np = static_cast<Eigen::Index>(body_.driven().size());
  L.xf.resize(nf);
  L.wf.resize(nf);
  L.x_prev = x_;
  L.f_set = Eigen::VectorXd::Zero(n);
  L.F_pre.resize(np);
  L.F_cur.resize(np);
  for (Eigen::Index i = 0; i < np; ++i) L.F_pre(i) = F_(body_.driven()[static_cast<size_t>(i)]);
}

void ExplicitScheme::lattice_pass(int k) {
  Lattice& L = *lattice_;
  const double dt = body_.dt(), t1 = (k + 1) * dt;
  const Eigen::VectorXd& f = body_.load();
  if ((k == 1 || body_.load_varies()) && f != L.f_set) {
    L.stepper->set_external_forces(f);
    L.f_set = f;
  }
  // f(x_k) at the driven DOFs, W(x_k); x_{k+1}, w_{k+1}.
  L.stepper->step_reporting(dt, body_.driven(), L.fint, L.W);
  L.stepper->state(L.xn, L.wn);
  body_.impose(L.xn, t1);
  const std::vector<int>& fixed = body_.fixed();
  for (size_t i = 0; i < fixed.size(); ++i) {
    const int d = fixed[i];
    const auto j = static_cast<Eigen::Index>(i);
    L.xf(j) = L.xn(d);
    L.wf(j) = L.wn(d) = (L.xn(d) - x_(d)) / dt;
  }
  L.stepper->set_dofs(fixed, L.xf, L.wf);
  L.W_from_pass = false;
  if (k < 2) return;  // step 1's state came from its flat step
  // Step k's state.
  const std::vector<int>& driven = body_.driven();
  for (size_t i = 0; i < driven.size(); ++i) {
    const int d = driven[i];
    const auto j = static_cast<Eigen::Index>(i);
    L.F_cur(j) = L.fint(j) + f(d) - body_.alpha() * body_.M()(d) * L.w(d);
  }
  v_ = mid_velocity(L.w, L.wn);
  for (int d : fixed) v_(d) = L.w(d);
  lattice_drive_work();
  L.W_from_pass = true;
}

void ExplicitScheme::lattice_drive_work() {
  Lattice& L = *lattice_;
  if (!body_.moving()) return;
  // Midpoint reactions of step n - 1 -> n, as in flat_step.
  const std::vector<int>& driven = body_.driven();
  for (size_t i = 0; i < driven.size(); ++i) {
    const int d = driven[i];
    const auto j = static_cast<Eigen::Index>(i);
    drive_work_ -= 0.5 * (L.F_pre(j) + L.F_cur(j)) * (x_(d) - L.x_prev(d));
  }
  L.F_pre.swap(L.F_cur);
}

void ExplicitScheme::lattice_after(int k) {
  Lattice& L = *lattice_;
  const double dt = body_.dt();
  const double alpha = body_.alpha();
  if (alpha > 0) dissipated_ += dt * alpha * L.wn.dot(body_.M().cwiseProduct(L.wn));
  L.x_prev.swap(x_);
  x_.swap(L.xn);
  L.w.swap(L.wn);
  if (body_.load_varies()) {
    body_.load_at((k + 1) * dt);
    body_.advance_load();
  }
}

void ExplicitScheme::lattice_final() {
  Lattice& L = *lattice_;
  Eigen::VectorXd F1;
  const Eigen::VectorXd aN = body_.accel(x_, L.w, body_.load(), &F1);
  v_ = end_velocity(L.w, aN, body_.dt());
  for (int d : body_.fixed()) v_(d) = L.w(d);
  const std::vector<int>& driven = body_.driven();
  for (size_t i = 0; i < driven.size(); ++i) L.F_cur(static_cast<Eigen::Index>(i)) = F1(driven[i]);
  lattice_drive_work();
  L.W_from_pass = false;
}

double ExplicitScheme::spring_energy() const {
  if (lattice_ && lattice_->W_from_pass) return lattice_->W;
  return TimeIntegrator::spring_energy();
}

}  // namespace mssfem::mss::detail
