// `simulate` (dynamics.hpp): the time loop around one TimeIntegrator, the per-step state and its
// checks (NaN/Inf, the energy blow-up guard), and the result.
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "dynamics/moving_body.hpp"
#include "dynamics/time_integrator.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::mss {

DynamicsProblem DynamicsProblem::held(const std::map<int, double>& dirichlet,
                                      Eigen::VectorXd f_ext) {
  DynamicsProblem p;
  PrescribedMotion& m = p.prescribed;
  m.values.resize(static_cast<Eigen::Index>(dirichlet.size()));
  for (const auto& [dof, value] : dirichlet) {
    m.values(static_cast<Eigen::Index>(m.dofs.size())) = value;
    m.dofs.push_back(dof);
  }
  p.load.constant = std::move(f_ext);
  return p;
}

namespace {

/// Stops a run whose total energy grows beyond max_energy_growth times the energy scale
/// (DynamicsOptions::max_energy_growth): only where a stable run cannot gain energy, with
/// held DOFs and a constant load.
class EnergyGuard {
 public:
  EnergyGuard(const detail::MovingBody& body, double growth)
      : growth_(body.moving() || body.load_varies() ? 0.0 : growth),
        dt_(body.dt()),
        stable_dt_(body.stable_dt()) {
    const Eigen::VectorXd& X = body.rest();
    const auto n = X.size();
    if (n > 0) {  // the rest bounding-box diagonal
      const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> P(X.data(), 3, n / 3);
      extent_ = (P.rowwise().maxCoeff() - P.rowwise().minCoeff()).norm();
    }
  }
  void check(const DynamicsState& st, const Eigen::VectorXd& f_ext) {
    if (st.step == 0) {
      e0_ = st.total_energy;
      scale_ = std::max(std::abs(st.kinetic) + std::abs(st.spring_energy), f_ext.norm() * extent_);
      if (!(scale_ > 0)) scale_ = std::numeric_limits<double>::min();
    } else if (growth_ > 0 && st.total_energy - e0_ > growth_ * scale_) {
      std::ostringstream os;
      os << "simulate: " << detail::step_at(st.step, st.time) << ": energy blow-up (total energy "
         << st.total_energy << " J rose from " << e0_ << " J by more than " << growth_
         << " x the energy scale " << scale_ << " J; dt = " << dt_ << " s, stable dt " << stable_dt_
         << " s)";
      throw SolverError(os.str());
    }
  }

 private:
  double growth_, dt_, stable_dt_, extent_ = 0, e0_ = 0, scale_ = 0;
};

}  // namespace

DynamicsResult simulate(ForceModel& model, const DynamicsProblem& problem,
                        const DynamicsOptions& opt) {
  const detail::IntegratorKind& kind = detail::integrator_kind(opt.integrator);
  detail::MovingBody body(model, problem, opt, kind.explicit_scheme);
  const std::unique_ptr<detail::TimeIntegrator> integ = kind.make(body, opt);
  DynamicsResult res;
  res.dt = body.dt();
  res.stable_dt = body.stable_dt();
  res.unstable_dt = body.unstable_dt();
  EnergyGuard guard(body, opt.max_energy_growth);
  const Eigen::VectorXd& X = body.rest();
  // The state of step `step` at time t, checked, recorded and passed to the callback.
  const auto report = [&](int step, double t) {
    const Eigen::VectorXd& x = integ->x();
    const Eigen::VectorXd& v = integ->v();
    const Eigen::VectorXd& f = body.load();
    DynamicsState st;
    st.step = step;
    st.time = t;
    st.x = &x;
    st.v = &v;
    st.kinetic = 0.5 * v.dot(body.M().cwiseProduct(v));
    st.spring_energy = integ->spring_energy();
    st.total_energy = st.kinetic + st.spring_energy - f.dot(x - X);
    st.drive_work = integ->drive_work();
    st.dissipated = integ->dissipated();
    st.newton_iterations = integ->step_newton_iterations();
    if (!std::isfinite(st.total_energy) || !x.allFinite())
      throw SolverError("simulate: " + detail::step_at(step, t) +
                        ": the state became NaN or Inf (unstable time step or inverted brick)");
    guard.check(st, f);
    res.total_energy.push_back(st.total_energy);
    return opt.callback ? opt.callback(st) : true;
  };
  bool go = report(0, 0.0);
  int step = 0;
  for (step = 1; go && step <= opt.steps; ++step) {
    const double t1 = step * res.dt;
    integ->step(step, t1);
    go = report(step, t1);
  }
  res.steps = step - 1;
  res.time = res.steps * res.dt;
  res.x = integ->x();
  res.v = integ->v();
  res.drive_work = integ->drive_work();
  res.dissipated = integ->dissipated();
  const detail::IntegratorReport r = integ->report();
  res.newton_iterations = r.newton_iterations;
  res.factorizations = r.factorizations;
  res.linear_iterations = r.linear_iterations;
  res.linear_solver = r.linear_solver;
  res.lattice_stepper = r.lattice_stepper;
  return res;
}

}  // namespace mssfem::mss
