// The body every integrator of `simulate` moves: checks, masses, damping, drive and load.
#include "dynamics/moving_body.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modes.hpp"

namespace mssfem::mss::detail {

std::string step_at(int step, double t) {
  std::ostringstream os;
  os << "step " << step << " (t = " << t << " s)";
  return os.str();
}

namespace {

void check_options(const DynamicsOptions& opt) {
  if (opt.steps < 0) throw InputError("simulate: steps must be >= 0");
  if (opt.alpha < 0 || opt.beta < 0 || !std::isfinite(opt.alpha) || !std::isfinite(opt.beta))
    throw InputError("simulate: damping alpha, beta must be finite and >= 0");
  if (opt.newton_max_iterations < 1 || !(opt.newton_rtol > 0))
    throw InputError("simulate: newton_max_iterations must be >= 1 and newton_rtol > 0");
  if (!(opt.reuse_factor_rate >= 0 && opt.reuse_factor_rate < 1))
    throw InputError("simulate: reuse_factor_rate = " + std::to_string(opt.reuse_factor_rate) +
                     "; must be in [0, 1)");
}

/// The driven DOFs, checked (after the options) against the model and the problem's sizes.
std::vector<int> checked_driven(const ForceModel& model, const DynamicsProblem& p,
                                const DynamicsOptions& opt) {
  check_options(opt);
  const int n = model.num_dofs();
  const std::vector<int>& dofs = p.prescribed.dofs;
  for (size_t i = 0; i < dofs.size(); ++i) {
    if (dofs[i] < 0 || dofs[i] >= n)
      throw InputError("simulate: driven dof " + std::to_string(dofs[i]) + " out of range");
    if (i > 0 && dofs[i] <= dofs[i - 1])
      throw InputError("simulate: driven dofs must be sorted and unique");
  }
  const auto sized = [](const Eigen::VectorXd& v, Eigen::Index expected) {
    return v.size() == 0 || (v.size() == expected && v.allFinite());
  };
  if (!sized(p.prescribed.values, static_cast<Eigen::Index>(dofs.size())))
    throw InputError("simulate: " + std::to_string(p.prescribed.values.size()) +
                     " held values for " + std::to_string(dofs.size()) +
                     " driven dofs, or not finite");
  if (!sized(p.load.constant, n))
    throw InputError("simulate: load vector size != 3 x nodes, or not finite");
  if (!sized(p.x0, n) || !sized(p.v0, n))
    throw InputError("simulate: initial positions or velocities: size != 3 x nodes, or not finite");
  return dofs;
}

}  // namespace

MovingBody::MovingBody(ForceModel& model, const DynamicsProblem& problem,
                       const DynamicsOptions& opt, bool explicit_scheme)
    : model_(model),
      motion_(problem.prescribed),
      load_(problem.load),
      x0_(problem.x0),
      v0_(problem.v0),
      driven_(checked_driven(model, problem, opt)),
      rs_(model.num_dofs(), with_planar_dofs(model, driven_)),
      alpha_(opt.alpha),
      beta_(opt.beta) {
  const int n = model.num_dofs();
  for (int d : rs_.fixed_dofs())
    if (!std::binary_search(driven_.begin(), driven_.end(), d)) held_.push_back(d);
  // Lumped masses on the flat DOFs; a free DOF without mass has no dynamics.
  M_ = Eigen::VectorXd::Zero(n);
  Minv_ = Eigen::VectorXd::Zero(n);
  for (int d = 0; d < n; ++d) M_(d) = model.masses()(d / 3);
  for (int d : rs_.free_dofs()) {
    if (!(M_(d) > 0))
      throw InputError("simulate: node " + std::to_string(d / 3) +
                       " has zero mass (rho = 0?); dynamics needs rho > 0");
    Minv_(d) = 1 / M_(d);
  }
  M_free_ = rs_.gather(M_);
  stable_dt_ = stable_time_step(model, rs_.fixed_dofs(), alpha_, beta_);
  dt_ = opt.dt;
  if (dt_ == 0) {
    if (!explicit_scheme)
      throw InputError("simulate: integrator " + std::string(kIntegrators.name(opt.integrator)) +
                       " needs a time step dt > 0");
    dt_ = opt.safety * stable_dt_;
  }
  if (!(dt_ > 0) || !std::isfinite(dt_))
    throw InputError("simulate: time step dt = " + std::to_string(dt_) + " s; must be > 0");
  unstable_ = explicit_scheme && dt_ > stable_dt_;
  if (unstable_ && !opt.allow_unstable) {
    std::ostringstream os;
    os << "simulate: time step dt = " << dt_ << " s exceeds the stable explicit step " << stable_dt_
       << " s (Gershgorin bound 2/omega_max); use dt <= " << stable_dt_ << " or an implicit scheme";
    throw InputError(os.str());
  }
  K0_ = model.tangent(model.rest_positions());
  if (load_varies()) {
    f_now_ = load_at(0.0);
  } else {
    f_now_ = load_.constant.size() ? load_.constant : Eigen::VectorXd::Zero(n);
  }
  f_ = &f_now_;
}

Eigen::VectorXd MovingBody::damping(const Eigen::VectorXd& v) const {
  Eigen::VectorXd c = alpha_ * M_.cwiseProduct(v);
  if (beta_ > 0) c += beta_ * (K0_ * v);
  return c;
}

Eigen::VectorXd MovingBody::accel(const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                                  const Eigen::VectorXd& f_ext, Eigen::VectorXd* F) const {
  Eigen::VectorXd f = model_.forces(x) + f_ext;
  if (damped()) f -= damping(v);
  if (F) *F = f;
  Eigen::VectorXd a = Minv_.cwiseProduct(f);
  for (int d : rs_.fixed_dofs()) a(d) = 0;
  return a;
}

Eigen::VectorXd MovingBody::displacement(double t) const {
  const auto nd = static_cast<Eigen::Index>(driven_.size());
  if (!motion_.displacement)
    return motion_.values.size() ? motion_.values : Eigen::VectorXd::Zero(nd);
  Eigen::VectorXd u = motion_.displacement(t);
  if (u.size() != nd || !u.allFinite())
    throw InputError("simulate: prescribed displacement at t = " + std::to_string(t) + " has " +
                     std::to_string(u.size()) + " entries (expected " + std::to_string(nd) +
                     ") or is not finite");
  return u;
}

void MovingBody::impose(Eigen::VectorXd& x, double t) const {
  const Eigen::VectorXd u = displacement(t);
  const Eigen::VectorXd& X = rest();
  for (size_t i = 0; i < driven_.size(); ++i)
    x(driven_[i]) = X(driven_[i]) + u(static_cast<Eigen::Index>(i));
  for (int d : held_) x(d) = X(d);
}

double MovingBody::reaction_work(const Eigen::VectorXd& R, const Eigen::VectorXd& dx) const {
  double w = 0;
  for (int d : driven_) w += R(d) * dx(d);
  return w;
}

Eigen::VectorXd MovingBody::initial_positions() const {
  Eigen::VectorXd x = x0_.size() ? x0_ : rest();
  impose(x, 0.0);
  return x;
}

Eigen::VectorXd MovingBody::initial_velocities() const {
  Eigen::VectorXd v = v0_.size() ? v0_ : Eigen::VectorXd::Zero(model_.num_dofs());
  for (int d : rs_.fixed_dofs()) v(d) = 0;
  return v;
}

const Eigen::VectorXd& MovingBody::load_at(double t1) {
  if (!load_varies()) return f_now_;
  f_next_ = load_.of_time(t1);
  if (f_next_.size() != model_.num_dofs() || !f_next_.allFinite())
    throw InputError("simulate: external load at t = " + std::to_string(t1) +
                     " has the wrong size or is not finite");
  return f_next_;
}

void MovingBody::advance_load() {
  if (load_varies()) f_now_.swap(f_next_);
}

double MovingBody::roundoff_floor() const {
  double kmax = 0;
  for (int d = 0; d < model_.num_dofs(); ++d) kmax = std::max(kmax, std::abs(K0_.coeff(d, d)));
  const Eigen::VectorXd& X = rest();
  const double extent =
      (unflatten(X).colwise().maxCoeff() - unflatten(X).colwise().minCoeff()).norm();
  return 64 * std::numeric_limits<double>::epsilon() * kmax * extent *
         std::sqrt(static_cast<double>(std::max(1, rs_.num_free())));
}

}  // namespace mssfem::mss::detail
