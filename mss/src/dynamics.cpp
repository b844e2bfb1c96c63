// Explicit and implicit time integration, stable step, dynamic relaxation (paper section 5.2).
#include "mssfem/mss/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/modes.hpp"
#include "mssfem/mss/reduced.hpp"

namespace mssfem::mss {

Integrator parse_integrator(const std::string& name) {
  if (name == "symplectic_euler") return Integrator::symplectic_euler;
  if (name == "velocity_verlet" || name == "verlet") return Integrator::velocity_verlet;
  if (name == "implicit_euler") return Integrator::implicit_euler;
  throw InputError("integrator '" + name +
                   "' is unknown; expected symplectic_euler, velocity_verlet or implicit_euler");
}

namespace {

struct Setup {
  std::vector<int> fixed;
  Eigen::VectorXd uD;
};

Setup setup(const ForceModel& model, const std::map<int, double>& dirichlet) {
  std::map<int, double> d = dirichlet;
  if (model.planar())
    for (int i = 0; i < model.num_nodes(); ++i) d.emplace(3 * i + 2, 0.0);
  Setup s;
  s.uD.resize(static_cast<Eigen::Index>(d.size()));
  for (const auto& [dof, val] : d) {
    if (dof < 0 || dof >= model.num_dofs())
      throw InputError("dynamics: Dirichlet dof " + std::to_string(dof) + " out of range");
    s.uD(static_cast<Eigen::Index>(s.fixed.size())) = val;
    s.fixed.push_back(dof);
  }
  return s;
}

/// Row sums of |K_ff| per free DOF.
Eigen::VectorXd gershgorin_rows(const SparseMatrix& Kff) {
  Eigen::VectorXd r = Eigen::VectorXd::Zero(Kff.rows());
  for (int c = 0; c < Kff.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(Kff, c); it; ++it) r(it.row()) += std::abs(it.value());
  return r;
}

double stable_from_omega(double w, double alpha, double beta) {
  if (!(w > 0)) return std::numeric_limits<double>::infinity();
  const double xi = alpha / (2 * w) + beta * w / 2;
  return 2 / w * (std::sqrt(1 + xi * xi) - xi);
}

}  // namespace

double stable_time_step(const ForceModel& model, const std::vector<int>& fixed_dofs, double alpha,
                        double beta) {
  ReducedSystem rs(model.num_dofs(), with_planar_dofs(model, fixed_dofs));
  const SparseMatrix Kff = rs.extract_ff(model.tangent(model.rest_positions()));
  const Eigen::VectorXd g = gershgorin_rows(Kff);
  double w2 = 0;
  for (int i = 0; i < rs.num_free(); ++i) {
    const int dof = rs.free_dofs()[static_cast<size_t>(i)];
    const double m = model.masses()(dof / 3);
    if (!(m > 0)) {
      throw InputError("dynamics: node " + std::to_string(dof / 3) +
                       " has zero mass (rho = 0?); explicit dynamics needs rho > 0");
    }
    w2 = std::max(w2, g(i) / m);
  }
  // Bound on omega over the spectrum: the damped limit is tightest at omega_max for beta > 0
  // and at the smallest omega for alpha > 0; use omega_max (conservative for beta, and alpha
  // only lowers the limit slightly there).
  return stable_from_omega(std::sqrt(w2), alpha, beta);
}

DynamicsResult simulate(ForceModel& model, const Eigen::VectorXd& f_ext,
                        const std::map<int, double>& dirichlet, const DynamicsOptions& opt,
                        const Eigen::VectorXd* x0, const Eigen::VectorXd* v0) {
  const int n = model.num_dofs();
  if (f_ext.size() != n) throw InputError("simulate: load vector size != 3 x nodes");
  if (opt.steps < 0) throw InputError("simulate: steps must be >= 0");
  if (opt.alpha < 0 || opt.beta < 0) throw InputError("simulate: damping alpha, beta must be >= 0");
  if (!(opt.reuse_factor_rate >= 0 && opt.reuse_factor_rate < 1))
    throw InputError("simulate: reuse_factor_rate = " + std::to_string(opt.reuse_factor_rate) +
                     "; must be in [0, 1)");
  const Setup su = setup(model, dirichlet);
  ReducedSystem rs(n, su.fixed);
  const bool expl = opt.integrator != Integrator::implicit_euler;
  DynamicsResult res;
  const Eigen::VectorXd& X = model.rest_positions();
  Eigen::VectorXd Minv = Eigen::VectorXd::Zero(n), Mv = Eigen::VectorXd::Zero(n);
  for (int d = 0; d < n; ++d) Mv(d) = model.masses()(d / 3);
  for (int d : rs.free_dofs()) {
    if (!(Mv(d) > 0))
      throw InputError("simulate: node " + std::to_string(d / 3) +
                       " has zero mass (rho = 0?); dynamics needs rho > 0");
    Minv(d) = 1 / Mv(d);
  }
  res.stable_dt = stable_time_step(model, su.fixed, opt.alpha, opt.beta);
  double dt = opt.dt;
  if (dt == 0) {
    if (!expl) throw InputError("simulate: implicit Euler needs an explicit dt > 0");
    dt = opt.safety * res.stable_dt;
  }
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError("simulate: dt = " + std::to_string(dt) + " s; must be > 0");
  if (expl && dt > res.stable_dt) {
    res.unstable_dt = true;
    if (!opt.allow_unstable) {
      std::ostringstream os;
      os << "simulate: time step dt = " << dt << " s exceeds the stable explicit step "
         << res.stable_dt << " s (Gershgorin bound 2/omega_max); use dt <= " << res.stable_dt
         << " or an implicit scheme";
      throw InputError(os.str());
    }
  }
  res.dt = dt;
  const SparseMatrix K0 = model.tangent(X);
  const bool damped = opt.alpha > 0 || opt.beta > 0;
  auto damping = [&](const Eigen::VectorXd& v) -> Eigen::VectorXd {
    Eigen::VectorXd c = opt.alpha * Mv.cwiseProduct(v);
    if (opt.beta > 0) c += opt.beta * (K0 * v);
    return c;
  };
  Eigen::VectorXd x = x0 ? *x0 : X;
  Eigen::VectorXd v = v0 ? *v0 : Eigen::VectorXd::Zero(n);
  for (size_t i = 0; i < su.fixed.size(); ++i) {
    x(su.fixed[i]) = X(su.fixed[i]) + su.uD(static_cast<Eigen::Index>(i));
    v(su.fixed[i]) = 0;
  }
  auto mask = [&](Eigen::VectorXd a) {
    for (int d : su.fixed) a(d) = 0;
    return a;
  };
  auto accel = [&](const Eigen::VectorXd& xx, const Eigen::VectorXd& vv) {
    Eigen::VectorXd f = model.forces(xx) + f_ext;
    if (damped) f -= damping(vv);
    return mask(Minv.cwiseProduct(f));
  };
  // Energy scale for the blow-up guard: rest bounding-box diagonal times |f_ext|.
  double extent = 0;
  if (n > 0) {
    const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> P(X.data(), 3, n / 3);
    extent = (P.rowwise().maxCoeff() - P.rowwise().minCoeff()).norm();
  }
  double e0 = 0, e_scale = 0;
  auto report = [&](int step, double t) {
    DynamicsState st;
    st.step = step;
    st.time = t;
    st.x = &x;
    st.v = &v;
    st.kinetic = 0.5 * v.dot(Mv.cwiseProduct(v));
    st.spring_energy = model.energy(x);
    st.total_energy = st.kinetic + st.spring_energy - f_ext.dot(x - X);
    if (!std::isfinite(st.total_energy)) {
      throw SolverError("simulate: step " + std::to_string(step) +
                        ": the state became NaN or Inf (unstable time step or inverted brick)");
    }
    if (step == 0) {
      e0 = st.total_energy;
      e_scale = std::max(std::abs(st.kinetic) + std::abs(st.spring_energy), f_ext.norm() * extent);
      if (!(e_scale > 0)) e_scale = std::numeric_limits<double>::min();
    } else if (opt.max_energy_growth > 0 &&
               st.total_energy - e0 > opt.max_energy_growth * e_scale) {
      std::ostringstream os;
      os << "simulate: step " << step << ": energy blow-up (total energy " << st.total_energy
         << " J rose from " << e0 << " J by more than " << opt.max_energy_growth
         << " x the energy scale " << e_scale << " J; dt = " << dt << " s, stable dt "
         << res.stable_dt << " s)";
      throw SolverError(os.str());
    }
    res.total_energy.push_back(st.total_energy);
    return opt.callback ? opt.callback(st) : true;
  };
  bool go = report(0, 0);
  Eigen::VectorXd a = accel(x, v);
  std::unique_ptr<LinearSolve> lin;
  if (!expl) lin = std::make_unique<LinearSolve>(LinearSolver::automatic, StaticOptions{}, false);
  bool have_factor = false;  // implicit Euler: the factor is kept across steps
  int step = 0;
  for (step = 1; go && step <= opt.steps; ++step) {
    switch (opt.integrator) {
      case Integrator::symplectic_euler:
        v += dt * accel(x, v);
        x += dt * v;
        break;
      case Integrator::velocity_verlet: {
        const Eigen::VectorXd vh = v + 0.5 * dt * a;
        x += dt * vh;
        a = accel(x, vh);
        v = vh + 0.5 * dt * a;
        break;
      }
      case Integrator::implicit_euler: {
        // R(x1) = M (x1 - x0 - dt v0) / dt^2 - f(x1) - f_ext + C (x1 - x0) / dt = 0
        const Eigen::VectorXd xo = x, vo = v;
        x = xo + dt * vo;
        for (size_t i = 0; i < su.fixed.size(); ++i) x(su.fixed[i]) = xo(su.fixed[i]);
        const Eigen::VectorXd Mfree = rs.gather(Mv);
        bool conv = false;
        double r_prev = std::numeric_limits<double>::infinity();
        for (int it = 0; it < opt.newton_max_iterations; ++it) {
          const Eigen::VectorXd vv = (x - xo) / dt;
          const Eigen::VectorXd fint = model.forces(x);
          const Eigen::VectorXd inertia = Mv.cwiseProduct(x - xo - dt * vo) / (dt * dt);
          Eigen::VectorXd R = inertia - fint - f_ext;
          if (damped) R += damping(vv);
          const Eigen::VectorXd r = rs.gather(R);
          // Scale: the sizes of the terms that balance (inertia, internal and external forces).
          const double scale =
              rs.gather(inertia).norm() + rs.gather(fint).norm() + rs.gather(f_ext).norm() + 1e-300;
          if (!std::isfinite(r.norm()))
            throw SolverError("simulate: implicit Euler step " + std::to_string(step) +
                              ": residual is NaN or Inf");
          if (r.norm() <= opt.newton_rtol * scale) {
            conv = true;
            break;
          }
          // Modified Newton: keep the factor while it contracts the residual fast enough.
          const double rn = r.norm();
          if (!have_factor || opt.reuse_factor_rate <= 0 || rn > opt.reuse_factor_rate * r_prev) {
            SparseMatrix J = model.tangent(x);
            if (opt.beta > 0) J += (opt.beta / dt) * K0;
            SparseMatrix Jff = rs.extract_ff(J);
            for (int i = 0; i < rs.num_free(); ++i)
              Jff.coeffRef(i, i) += Mfree(i) * (1 / (dt * dt) + opt.alpha / dt);
            lin->factor(Jff, "implicit Euler step " + std::to_string(step));
            have_factor = true;
            ++res.factorizations;
          }
          r_prev = rn;
          ++res.newton_iterations;
          x -= rs.scatter(lin->solve(r, "implicit Euler step " + std::to_string(step)));
        }
        if (!conv)
          throw SolverError("simulate: implicit Euler step " + std::to_string(step) +
                            ": Newton did not converge in " +
                            std::to_string(opt.newton_max_iterations) + " iterations");
        v = mask((x - xo) / dt);
        break;
      }
    }
    go = report(step, step * dt);
  }
  res.steps = step - 1;
  res.time = res.steps * dt;
  res.x = x;
  res.v = v;
  return res;
}

RelaxationResult dynamic_relaxation(ForceModel& model, const Eigen::VectorXd& f_ext,
                                    const std::map<int, double>& dirichlet,
                                    const RelaxationOptions& opt) {
  const int n = model.num_dofs();
  if (f_ext.size() != n) throw InputError("dynamic_relaxation: load vector size != 3 x nodes");
  const Setup su = setup(model, dirichlet);
  ReducedSystem rs(n, su.fixed);
  const Eigen::VectorXd& X = model.rest_positions();
  // Fictitious masses: omega_max^2 <= max_i sum_j |K_ij| / m_i = 1 / safety, dt = 1 stable.
  const Eigen::VectorXd g = gershgorin_rows(rs.extract_ff(model.tangent(X)));
  Eigen::VectorXd minv = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < rs.num_free(); ++i) {
    if (!(g(i) > 0))
      throw SolverError("dynamic_relaxation: free dof " +
                        std::to_string(rs.free_dofs()[static_cast<size_t>(i)]) +
                        " has no stiffness");
    minv(rs.free_dofs()[static_cast<size_t>(i)]) = 4 * opt.safety / g(i);  // dt = 1 < 2/omega
  }
  Eigen::VectorXd x = X, v = Eigen::VectorXd::Zero(n);
  for (size_t i = 0; i < su.fixed.size(); ++i)
    x(su.fixed[i]) = X(su.fixed[i]) + su.uD(static_cast<Eigen::Index>(i));
  double ke_prev = 0;
  bool restarted = true;
  RelaxationResult res;
  for (int step = 0; step < opt.max_steps; ++step) {
    const Eigen::VectorXd R = model.forces(x) + f_ext;
    const double rn = rs.gather(R).norm();
    const double ref = f_ext.norm() + rs.gather_fixed(R).norm();
    if (!std::isfinite(rn))
      throw SolverError("dynamic_relaxation: step " + std::to_string(step) + ": NaN or Inf");
    if (rn <= opt.rtol * ref) {
      res.steps = step;
      res.residual = rn;
      res.x = x;
      res.displacements = unflatten(x - X);
      return res;
    }
    // Leapfrog, dt = 1; after a restart from rest the first half step is v = 1/2 M^-1 R (a full
    // step from rest is a gradient step, stable only for omega^2 < 2).
    v += (restarted ? 0.5 : 1.0) * minv.cwiseProduct(R);
    restarted = false;
    double ke = 0;
    for (int d : rs.free_dofs()) ke += 0.5 * v(d) * v(d) / minv(d);
    if (ke < ke_prev) {
      // Kinetic damping: past the peak, restart from rest.
      v.setZero();
      ke_prev = 0;
      restarted = true;
    } else {
      ke_prev = ke;
    }
    x += v;
  }
  throw SolverError("dynamic_relaxation: no convergence in " + std::to_string(opt.max_steps) +
                    " steps");
}

}  // namespace mssfem::mss
