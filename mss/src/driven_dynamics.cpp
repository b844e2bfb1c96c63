// Dynamics with moving prescribed DOFs (issue 7): implicit Euler and explicit schemes.
#include "mssfem/mss/driven_dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/modes.hpp"
#include "mssfem/mss/reduced.hpp"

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
  auto impose = [&](Eigen::VectorXd& x, double t) {
    const Eigen::VectorXd u = uD(t);
    for (size_t i = 0; i < nd; ++i)
      x(motion.dofs[i]) = X(motion.dofs[i]) + u(static_cast<Eigen::Index>(i));
    for (int d : all_fixed)
      if (!std::binary_search(fixed.begin(), fixed.end(), d)) x(d) = X(d);
  };

  Eigen::VectorXd Mv(n), Minv = Eigen::VectorXd::Zero(n);
  for (int d = 0; d < n; ++d) Mv(d) = model.masses()(d / 3);
  for (int d : rs.free_dofs()) {
    if (!(Mv(d) > 0))
      throw InputError("simulate_driven: node " + std::to_string(d / 3) +
                       " has zero mass (rho = 0?); dynamics needs rho > 0");
    Minv(d) = 1 / Mv(d);
  }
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
  const SparseMatrix K0 = model.tangent(X);
  // Round-off floor of the residual: forces of size k_max * L * eps on every free DOF.
  double kmax = 0;
  for (int d = 0; d < n; ++d) kmax = std::max(kmax, std::abs(K0.coeff(d, d)));
  const double extent =
      (unflatten(X).colwise().maxCoeff() - unflatten(X).colwise().minCoeff()).norm();
  const double r_floor = 64 * std::numeric_limits<double>::epsilon() * kmax * extent *
                         std::sqrt(static_cast<double>(std::max(1, rs.num_free())));
  const bool damped = opt.alpha > 0 || opt.beta > 0;
  auto damping = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    Eigen::VectorXd c = opt.alpha * Mv.cwiseProduct(v);
    if (opt.beta > 0) c += opt.beta * (K0 * v);
    return c;
  };

  Eigen::VectorXd x = X, v = Eigen::VectorXd::Zero(n);
  impose(x, 0.0);
  Eigen::VectorXd f = fext(0.0);
  double drive_work = 0, dissipated = 0;
  int newton_its = 0;
  auto report = [&](int step, double t) {
    DrivenState st;
    st.step = step;
    st.time = t;
    st.x = &x;
    st.v = &v;
    st.kinetic = 0.5 * v.dot(Mv.cwiseProduct(v));
    st.spring_energy = model.energy(x);
    st.total_energy = st.kinetic + st.spring_energy - f.dot(x - X);
    st.drive_work = drive_work;
    st.dissipated = dissipated;
    st.newton_iterations = newton_its;
    if (!std::isfinite(st.total_energy) || !x.allFinite())
      throw SolverError("simulate_driven: " + at(step, t) +
                        ": the state became NaN or Inf (unstable time step or inverted brick)");
    res.total_energy.push_back(st.total_energy);
    return opt.callback ? opt.callback(st) : true;
  };
  // Residual at the prescribed DOFs = their reaction (force the drive applies).
  auto reaction_work = [&](const Eigen::VectorXd& R, const Eigen::VectorXd& dx) {
    double w = 0;
    for (int d : fixed) w += R(d) * dx(d);
    return w;
  };
  auto accel = [&](const Eigen::VectorXd& xx, const Eigen::VectorXd& vv, const Eigen::VectorXd& ff,
                   Eigen::VectorXd* total_force) {
    Eigen::VectorXd F = model.forces(xx) + ff;
    if (damped) F -= damping(vv);
    if (total_force) *total_force = F;
    Eigen::VectorXd a = Minv.cwiseProduct(F);
    for (int d : all_fixed) a(d) = 0;
    return a;
  };

  bool go = report(0, 0.0);
  std::unique_ptr<LinearSolve> lin;
  if (!expl) lin = std::make_unique<LinearSolve>(opt.linear, StaticOptions{}, false);
  const Eigen::VectorXd Mfree = rs.gather(Mv);
  bool have_factor = false;
  Eigen::VectorXd F_now;
  Eigen::VectorXd a = expl ? accel(x, v, f, &F_now) : Eigen::VectorXd();
  int step = 0;
  for (step = 1; go && step <= opt.steps; ++step) {
    const double t0 = (step - 1) * dt, t1 = step * dt;
    const Eigen::VectorXd xo = x, vo = v;
    const Eigen::VectorXd f1 = fext(t1);
    newton_its = 0;
    switch (opt.integrator) {
      case Integrator::symplectic_euler:
      case Integrator::velocity_verlet: {
        // Both explicit schemes: velocity Verlet on the free DOFs (symplectic Euler kicks once).
        const bool verlet = opt.integrator == Integrator::velocity_verlet;
        Eigen::VectorXd vh = verlet ? Eigen::VectorXd(v + 0.5 * dt * a)
                                    : Eigen::VectorXd(v + dt * accel(x, v, f, &F_now));
        x += dt * vh;
        impose(x, t1);
        for (int d : all_fixed) vh(d) = (x(d) - xo(d)) / dt;
        // Work of the drive over the step: reaction (-F at prescribed DOFs, midpoint) . dx.
        const Eigen::VectorXd Fo = F_now;
        Eigen::VectorXd F1;
        a = accel(x, vh, f1, &F1);
        drive_work += reaction_work(-0.5 * (Fo + F1), x - xo);
        if (damped) dissipated += dt * vh.dot(damping(vh));
        v = verlet ? Eigen::VectorXd(vh + 0.5 * dt * a) : vh;
        for (int d : all_fixed) v(d) = vh(d);
        F_now = F1;
        break;
      }
      case Integrator::implicit_euler: {
        // R(x1) = M (x1 - x0 - dt v0) / dt^2 - f(x1) - f_ext(t1) + C (x1 - x0) / dt = 0
        x = xo + dt * vo;
        impose(x, t1);
        bool conv = false;
        double prev = 0;
        Eigen::VectorXd R;
        for (int it = 0; it <= opt.newton_max_iterations; ++it) {
          const Eigen::VectorXd vv = (x - xo) / dt;
          const Eigen::VectorXd fint = model.forces(x);
          const Eigen::VectorXd inertia = Mv.cwiseProduct(x - xo - dt * vo) / (dt * dt);
          R = inertia - fint - f1;
          if (damped) R += damping(vv);
          const Eigen::VectorXd r = rs.gather(R);
          const double rn = r.norm();
          const double scale =
              rs.gather(inertia).norm() + rs.gather(fint).norm() + rs.gather(f1).norm() + 1e-300;
          if (!std::isfinite(rn))
            throw SolverError("simulate_driven: implicit Euler " + at(step, t1) +
                              ": residual is NaN or Inf (inverted brick? reduce the time step)");
          if (rn <= opt.newton_rtol * scale || rn <= r_floor) {
            conv = true;
            break;
          }
          if (it == opt.newton_max_iterations) break;
          const bool slow = it > 0 && rn > opt.reuse_factor_rate * prev;
          if (!have_factor || opt.reuse_factor_rate <= 0 || slow) {
            SparseMatrix J = model.tangent(x);
            if (opt.beta > 0) J += (opt.beta / dt) * K0;
            SparseMatrix Jff = rs.extract_ff(J);
            for (int i = 0; i < rs.num_free(); ++i)
              Jff.coeffRef(i, i) += Mfree(i) * (1 / (dt * dt) + opt.alpha / dt);
            lin->factor(Jff, "implicit Euler " + at(step, t1));
            have_factor = true;
            ++res.factorizations;
          }
          prev = rn;
          x -= rs.scatter(lin->solve(r, "implicit Euler " + at(step, t1)));
          ++newton_its;
        }
        if (!conv)
          throw SolverError("simulate_driven: implicit Euler " + at(step, t1) +
                            ": Newton did not converge in " +
                            std::to_string(opt.newton_max_iterations) +
                            " iterations (reduce the time step or the drag speed)");
        drive_work += reaction_work(R, x - xo);
        v = (x - xo) / dt;
        if (damped) dissipated += dt * v.dot(damping(v));
        for (int d : all_fixed)
          if (!std::binary_search(fixed.begin(), fixed.end(), d)) v(d) = 0;
        res.newton_iterations += newton_its;
        break;
      }
    }
    (void)t0;
    f = f1;
    go = report(step, t1);
  }
  res.steps = step - 1;
  res.time = res.steps * dt;
  res.x = x;
  res.v = v;
  res.drive_work = drive_work;
  res.dissipated = dissipated;
  res.linear_solver = lin ? lin->name() : "explicit";
  return res;
}

}  // namespace mssfem::mss
