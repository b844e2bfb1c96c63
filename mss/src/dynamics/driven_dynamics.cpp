// Dynamics with moving prescribed DOFs: implicit Euler and explicit schemes.
#include "mssfem/mss/dynamics/driven_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "dynamics/integrator_loop.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/lattice/explicit_stepper.hpp"
#include "mssfem/mss/solvers/modes.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss {
namespace {

std::string at(int step, double t) {
  std::ostringstream os;
  os << "step " << step << " (t = " << t << " s)";
  return os.str();
}

}  // namespace

DrivenResult simulate_driven(ForceModel& model, const PrescribedMotion& motion,
                             const std::function<Eigen::VectorXd(double t)>& f_ext_fn,
                             const DrivenOptions& opt) {
  const int n = model.num_dofs();
  if (opt.steps < 0) throw InputError("simulate_driven: steps must be >= 0");
  if (opt.alpha < 0 || opt.beta < 0 || !std::isfinite(opt.alpha) || !std::isfinite(opt.beta))
    throw InputError("simulate_driven: damping alpha, beta must be finite and >= 0");
  if (opt.newton_max_iterations < 1 || !(opt.newton_rtol > 0))
    throw InputError("simulate_driven: newton_max_iterations must be >= 1 and newton_rtol > 0");
  // Prescribed DOFs (plus the z DOFs of planar models, held at rest).
  std::vector<int> fixed = motion.dofs;
  for (size_t i = 0; i < fixed.size(); ++i) {
    if (fixed[i] < 0 || fixed[i] >= n)
      throw InputError("simulate_driven: prescribed dof " + std::to_string(fixed[i]) +
                       " out of range");
    if (i > 0 && fixed[i] <= fixed[i - 1])
      throw InputError("simulate_driven: prescribed dofs must be sorted and unique");
  }
  const size_t nd = motion.dofs.size();
  const std::vector<int> all_fixed = with_planar_dofs(model, fixed);
  ReducedSystem rs(n, all_fixed);
  const Eigen::VectorXd& X = model.rest_positions();
  auto uD = [&](double t) -> Eigen::VectorXd {
    if (!motion.displacement) return Eigen::VectorXd::Zero(static_cast<Eigen::Index>(nd));
    Eigen::VectorXd u = motion.displacement(t);
    if (u.size() != static_cast<Eigen::Index>(nd) || !u.allFinite())
      throw InputError("simulate_driven: prescribed displacement at t = " + std::to_string(t) +
                       " has " + std::to_string(u.size()) + " entries (expected " +
                       std::to_string(nd) + ") or is not finite");
    return u;
  };
  auto fext = [&](double t) -> Eigen::VectorXd {
    if (!f_ext_fn) return Eigen::VectorXd::Zero(n);
    Eigen::VectorXd f = f_ext_fn(t);
    if (f.size() != n || !f.allFinite())
      throw InputError("simulate_driven: external load at t = " + std::to_string(t) +
                       " has the wrong size or is not finite");
    return f;
  };
  std::vector<int> held;  // the planar z DOFs: all_fixed but not prescribed
  for (int d : all_fixed)
    if (!std::binary_search(fixed.begin(), fixed.end(), d)) held.push_back(d);
  auto impose = [&](Eigen::VectorXd& x, double t) {
    const Eigen::VectorXd u = uD(t);
    for (size_t i = 0; i < nd; ++i)
      x(motion.dofs[i]) = X(motion.dofs[i]) + u(static_cast<Eigen::Index>(i));
    for (int d : held) x(d) = X(d);
  };

  if (opt.integrator == Integrator::newmark)
    throw InputError(
        "simulate_driven: integrator newmark is not available for prescribed "
        "motions; use velocity_verlet or implicit_euler");
  detail::DofMasses masses = detail::dof_masses(model, rs, "simulate_driven");
  const Eigen::VectorXd Minv = masses.Minv;
  const bool expl = opt.integrator != Integrator::implicit_euler;
  DrivenResult res;
  res.stable_dt = stable_time_step(model, all_fixed, opt.alpha, opt.beta);
  double dt = opt.dt;
  if (dt == 0) {
    if (!expl) throw InputError("simulate_driven: implicit Euler needs a time step dt > 0");
    dt = opt.safety * res.stable_dt;
  }
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError("simulate_driven: time step dt = " + std::to_string(dt) + " s; must be > 0");
  if (expl && dt > res.stable_dt && !opt.allow_unstable) {
    std::ostringstream os;
    os << "simulate_driven: time step dt = " << dt << " s exceeds the stable explicit step "
       << res.stable_dt << " s; use a smaller dt or implicit Euler";
    throw InputError(os.str());
  }
  res.dt = dt;
  detail::TimeLoop loop(model, rs, std::move(masses), dt, opt.alpha, opt.beta);
  const SparseMatrix& K0 = loop.rest_tangent();
  const Eigen::VectorXd& Mv = loop.M();
  // Round-off floor of the residual: forces of size k_max * L * eps on every free DOF.
  double kmax = 0;
  for (int d = 0; d < n; ++d) kmax = std::max(kmax, std::abs(K0.coeff(d, d)));
  const double extent =
      (unflatten(X).colwise().maxCoeff() - unflatten(X).colwise().minCoeff()).norm();
  const double r_floor = 64 * std::numeric_limits<double>::epsilon() * kmax * extent *
                         std::sqrt(static_cast<double>(std::max(1, rs.num_free())));
  if (!expl) {
    detail::ImplicitEulerOptions io;
    io.linear = opt.linear;
    io.max_iterations = opt.newton_max_iterations;
    io.rtol = opt.newton_rtol;
    io.reuse_factor_rate = opt.reuse_factor_rate;
    io.r_floor = r_floor;
    io.test_after_last_update = true;
    io.caller = "simulate_driven";
    io.nan_hint = " (inverted brick? reduce the time step)";
    io.newton_hint = " (reduce the time step or the drag speed)";
    loop.use_implicit_euler(std::move(io));
  }

  Eigen::VectorXd x = X, v = Eigen::VectorXd::Zero(n);
  impose(x, 0.0);
  Eigen::VectorXd f = fext(0.0);
  double drive_work = 0, dissipated = 0;
  int newton_its = 0;
  detail::StepHooks hooks;
  // The state of step `step` at time t: x, v and the spring energy W(x) there.
  auto emit = [&](int step, double t, const Eigen::VectorXd& xs, const Eigen::VectorXd& vs,
                  double W) {
    DrivenState st;
    st.step = step;
    st.time = t;
    st.x = &xs;
    st.v = &vs;
    st.kinetic = 0.5 * vs.dot(Mv.cwiseProduct(vs));
    st.spring_energy = W;
    st.total_energy = st.kinetic + st.spring_energy - f.dot(xs - X);
    st.drive_work = drive_work;
    st.dissipated = dissipated;
    st.newton_iterations = newton_its;
    if (!std::isfinite(st.total_energy) || !xs.allFinite())
      throw SolverError("simulate_driven: " + at(step, t) +
                        ": the state became NaN or Inf (unstable time step or inverted brick)");
    res.total_energy.push_back(st.total_energy);
    return opt.callback ? opt.callback(st) : true;
  };
  hooks.report = [&](int step, double t) { return emit(step, t, x, v, model.energy(x)); };
  // Residual at the prescribed DOFs = their reaction (force the drive applies).
  auto reaction_work = [&](const Eigen::VectorXd& R, const Eigen::VectorXd& dx) {
    double w = 0;
    for (int d : fixed) w += R(d) * dx(d);
    return w;
  };
  Eigen::VectorXd F_now, a, vh_last;
  hooks.start = [&] {
    if (expl) a = loop.accel(x, v, f, &F_now);
  };
  hooks.advance = [&](int step, double t1) {
    const Eigen::VectorXd xo = x, vo = v;
    const Eigen::VectorXd f1 = fext(t1);
    newton_its = 0;
    switch (opt.integrator) {
      case Integrator::symplectic_euler:
      case Integrator::velocity_verlet: {
        // Both explicit schemes: velocity Verlet on the free DOFs (symplectic Euler kicks once).
        const bool verlet = opt.integrator == Integrator::velocity_verlet;
        Eigen::VectorXd vh = verlet ? Eigen::VectorXd(v + 0.5 * dt * a)
                                    : Eigen::VectorXd(v + dt * loop.accel(x, v, f, &F_now));
        x += dt * vh;
        impose(x, t1);
        for (int d : all_fixed) vh(d) = (x(d) - xo(d)) / dt;
        // Work of the drive over the step: reaction (-F at prescribed DOFs, midpoint) . dx.
        const Eigen::VectorXd Fo = F_now;
        Eigen::VectorXd F1;
        a = loop.accel(x, vh, f1, &F1);
        drive_work += reaction_work(-0.5 * (Fo + F1), x - xo);
        if (loop.damped()) dissipated += dt * vh.dot(loop.damping(vh));
        v = verlet ? Eigen::VectorXd(vh + 0.5 * dt * a) : vh;
        vh_last = vh;
        for (int d : all_fixed) v(d) = vh(d);
        F_now = F1;
        break;
      }
      case Integrator::implicit_euler: {
        // Newton per step (TimeLoop::implicit_euler), the prescribed DOFs at X + u_D(t1).
        const Eigen::VectorXd R = loop.implicit_euler(
            x, xo, vo, f1, [&](Eigen::VectorXd& y) { impose(y, t1); }, at(step, t1));
        newton_its = loop.step_iterations();
        drive_work += reaction_work(R, x - xo);
        v = (x - xo) / dt;
        if (loop.damped()) dissipated += dt * v.dot(loop.damping(v));
        for (int d : held) v(d) = 0;
        break;
      }
      case Integrator::newmark:  // refused above
        break;
    }
    f = f1;
  };
  // Steps 2.. of an explicit scheme through `fast`, from the state of step 1 (x, v, vh_last,
  // F_now, f); returns the last step reported.
  std::unique_ptr<ExplicitStepper> fast;
  auto run_lattice = [&]() {
    const bool verlet = opt.integrator == Integrator::velocity_verlet;
    std::vector<int> every(static_cast<size_t>(n));
    for (int d = 0; d < n; ++d) every[static_cast<size_t>(d)] = d;
    Eigen::VectorXd w = verlet ? vh_last : v;  // the stepper's velocity: vh_{n-1/2} or v_n
    fast->set_dofs(every, x, w);
    fast->set_damping(opt.alpha);
    const auto nf = static_cast<Eigen::Index>(all_fixed.size());
    const auto np = static_cast<Eigen::Index>(fixed.size());
    Eigen::VectorXd fint, xn, wn, xf(nf), wf(nf), x_prev = x, f_set = Eigen::VectorXd::Zero(n);
    Eigen::VectorXd F_pre(np), F_cur(np);  // total force at the prescribed DOFs, steps n-1, n
    for (Eigen::Index i = 0; i < np; ++i) F_pre(i) = F_now(fixed[static_cast<size_t>(i)]);
    double W = 0;
    auto total_force = [&](const Eigen::VectorXd& fi, const Eigen::VectorXd& vel) {
      for (Eigen::Index i = 0; i < np; ++i) {
        const int d = fixed[static_cast<size_t>(i)];
        F_cur(i) = fi(i) + f(d) - opt.alpha * Mv(d) * vel(d);
      }
    };
    auto add_drive_work = [&] {  // midpoint reactions of step n-1 -> n, as above
      for (Eigen::Index i = 0; i < np; ++i) {
        const int d = fixed[static_cast<size_t>(i)];
        drive_work -= 0.5 * (F_pre(i) + F_cur(i)) * (x(d) - x_prev(d));
      }
    };
    for (int step = 1; step < opt.steps; ++step) {
      const double t1 = (step + 1) * dt;
      if (f_ext_fn && f != f_set) {
        fast->set_external_forces(f);
        f_set = f;
      }
      fast->step_reporting(dt, fixed, fint, W);  // f(x_n) at `fixed`, W(x_n); x_{n+1}, w_{n+1}
      fast->state(xn, wn);
      impose(xn, t1);
      for (Eigen::Index i = 0; i < nf; ++i) {
        const int d = all_fixed[static_cast<size_t>(i)];
        xf(i) = xn(d);
        wf(i) = wn(d) = (xn(d) - x(d)) / dt;
      }
      fast->set_dofs(all_fixed, xf, wf);
      // Step n's report (step 1's came from the first step).
      if (step >= 2) {
        total_force(fint, w);
        if (verlet) {
          v = 0.5 * (w + wn);  // vh_{n-1/2} + dt a_n / 2
          for (int d : all_fixed) v(d) = w(d);
        } else {
          v = w;
        }
        add_drive_work();
        F_pre.swap(F_cur);
        if (!emit(step, step * dt, x, v, W)) return step;
      }
      // Step n -> n+1.
      if (opt.alpha > 0) dissipated += dt * opt.alpha * wn.dot(Mv.cwiseProduct(wn));
      x_prev.swap(x);
      x.swap(xn);
      w.swap(wn);
      if (f_ext_fn) f = fext(t1);  // else zero throughout
    }
    // The last step's report: its acceleration from one more force evaluation.
    Eigen::VectorXd F1;
    const Eigen::VectorXd aN = loop.accel(x, w, f, &F1);
    v = verlet ? Eigen::VectorXd(w + 0.5 * dt * aN) : w;
    for (int d : all_fixed) v(d) = w(d);
    for (Eigen::Index i = 0; i < np; ++i) F_cur(i) = F1(fixed[static_cast<size_t>(i)]);
    add_drive_work();
    emit(opt.steps, opt.steps * dt, x, v, model.energy(x));
    return opt.steps;
  };
  // Explicit schemes on a brick lattice with mass-proportional damping only: step 1 as above,
  // then every step in one structure-of-arrays pass (ExplicitStepper), each step's report
  // completed from the next pass (its forces and energy at x_n, and for velocity Verlet
  // v_n = vh_{n-1/2} + dt a_n / 2 from the two half-step velocities).
  auto* msm = dynamic_cast<MassSpringModel*>(&model);
  if (expl && opt.beta == 0 && msm && opt.steps >= 2 && opt.lattice_stepper) {
    fast = std::make_unique<ExplicitStepper>(*msm, X, Eigen::VectorXd::Zero(n), Minv,
                                             Eigen::VectorXd::Zero(n));
    if (!fast->structure_of_arrays()) fast.reset();
  }
  if (!fast) {
    res.steps = loop.run(opt.steps, hooks);
  } else {
    res.steps = loop.run(1, hooks);
    if (res.steps == 1) res.steps = run_lattice();
    res.lattice_stepper = true;
  }
  res.time = res.steps * dt;
  res.x = x;
  res.v = v;
  res.drive_work = drive_work;
  res.dissipated = dissipated;
  res.newton_iterations = loop.newton_iterations();
  res.factorizations = loop.factorizations();
  res.linear_iterations = loop.linear_iterations();
  res.linear_solver = loop.linear_solver();
  return res;
}

}  // namespace mssfem::mss
