// Explicit and implicit time integration, stable step, dynamic relaxation (paper section 5.2),
// and the time loop shared with simulate_driven (integrator_loop.hpp).
#include "mssfem/mss/dynamics/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>
#include <utility>

#include "solvers/gmres.hpp"
#include "dynamics/integrator_loop.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modes.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "lattice/multigrid_choice.hpp"

namespace mssfem::mss {

Integrator parse_integrator(const std::string& name) {
  if (name == "symplectic_euler") return Integrator::symplectic_euler;
  if (name == "velocity_verlet" || name == "verlet") return Integrator::velocity_verlet;
  if (name == "implicit_euler") return Integrator::implicit_euler;
  if (name == "newmark") return Integrator::newmark;
  throw InputError(
      "integrator '" + name +
      "' is unknown; expected symplectic_euler, velocity_verlet, implicit_euler or newmark");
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

// ---- The shared time loop (integrator_loop.hpp): lumped masses, Rayleigh damping, implicit
// Euler Newton and the step loop.
namespace detail {

DofMasses dof_masses(const ForceModel& model, const ReducedSystem& rs, const std::string& caller) {
  const int n = model.num_dofs();
  DofMasses m{Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n)};
  for (int d = 0; d < n; ++d) m.M(d) = model.masses()(d / 3);
  for (int d : rs.free_dofs()) {
    if (!(m.M(d) > 0))
      throw InputError(caller + ": node " + std::to_string(d / 3) +
                       " has zero mass (rho = 0?); dynamics needs rho > 0");
    m.Minv(d) = 1 / m.M(d);
  }
  return m;
}

TimeLoop::TimeLoop(ForceModel& model, const ReducedSystem& rs, DofMasses masses, double dt,
                   double alpha, double beta)
    : model_(model),
      rs_(rs),
      masses_(std::move(masses)),
      Mfree_(rs.gather(masses_.M)),
      dt_(dt),
      alpha_(alpha),
      beta_(beta),
      K0_(model.tangent(model.rest_positions())) {}

TimeLoop::~TimeLoop() = default;

void TimeLoop::use_implicit_euler(ImplicitEulerOptions opt) {
  implicit_ = std::move(opt);
  const ImplicitEulerOptions& o = implicit_;
  try {
    mg_ = choose_lattice_multigrid(model_, rs_.fixed_dofs(), o.linear, o.multigrid_min_dofs,
                                   o.multigrid);
  } catch (const InputError& e) {
    throw InputError(o.caller + ": " + e.what());
  }
  if (!mg_) lin_ = std::make_unique<LinearSolve>(implicit_.linear, StaticOptions{}, false);
}

Eigen::VectorXd TimeLoop::damping(const Eigen::VectorXd& v) const {
  Eigen::VectorXd c = alpha_ * masses_.M.cwiseProduct(v);
  if (beta_ > 0) c += beta_ * (K0_ * v);
  return c;
}

Eigen::VectorXd TimeLoop::accel(const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                                const Eigen::VectorXd& f_ext, Eigen::VectorXd* F) const {
  Eigen::VectorXd f = model_.forces(x) + f_ext;
  if (damped()) f -= damping(v);
  if (F) *F = f;
  Eigen::VectorXd a = masses_.Minv.cwiseProduct(f);
  for (int d : rs_.fixed_dofs()) a(d) = 0;
  return a;
}

Eigen::VectorXd TimeLoop::implicit_euler(Eigen::VectorXd& x, const Eigen::VectorXd& xo,
                                         const Eigen::VectorXd& vo, const Eigen::VectorXd& f1,
                                         const std::function<void(Eigen::VectorXd&)>& constrain,
                                         const std::string& where, const Eigen::VectorXd* a0) {
  const ImplicitEulerOptions& o = implicit_;
  const double dt = dt_;
  // Implicit Euler: a1 = (x1 - x0 - dt v0) / dt^2, v1 = (x1 - x0) / dt. Newmark average
  // acceleration (a0 given): a1 = 4 (x1 - x0 - dt v0) / dt^2 - a0, v1 = 2 (x1 - x0) / dt - v0.
  const double c = a0 ? 4.0 : 1.0, dvdx = a0 ? 2 / dt : 1 / dt;
  x = xo + dt * vo;
  if (a0) x += 0.25 * dt * dt * *a0;
  constrain(x);
  const std::string scheme = a0 ? "Newmark" : "implicit Euler";
  step_iterations_ = 0;
  bool conv = false;
  double r_prev = 0;
  Eigen::VectorXd R;
  for (int it = 0; it < o.max_iterations || (o.test_after_last_update && it == o.max_iterations);
       ++it) {
    const Eigen::VectorXd vv =
        a0 ? Eigen::VectorXd(2 * (x - xo) / dt - vo) : Eigen::VectorXd((x - xo) / dt);
    const Eigen::VectorXd fint = model_.forces(x);
    Eigen::VectorXd inertia = masses_.M.cwiseProduct(c * (x - xo - dt * vo) / (dt * dt));
    if (a0) inertia -= masses_.M.cwiseProduct(*a0);
    R = inertia - fint - f1;
    if (damped()) R += damping(vv);
    const Eigen::VectorXd r = rs_.gather(R);
    const double rn = r.norm();
    // Scale: the sizes of the terms that balance (inertia, internal and external forces).
    const double scale =
        rs_.gather(inertia).norm() + rs_.gather(fint).norm() + rs_.gather(f1).norm() + 1e-300;
    if (!std::isfinite(rn))
      throw SolverError(o.caller + ": " + scheme + " " + where + ": residual is NaN or Inf" +
                        o.nan_hint);
    if (rn <= o.rtol * scale || rn <= o.r_floor) {
      conv = true;
      break;
    }
    if (it == o.max_iterations) break;
    // Modified Newton: keep the factor while it contracts the residual fast enough.
    const bool slow = it > 0 && rn > o.reuse_factor_rate * r_prev;
    if (!have_factor_ || o.reuse_factor_rate <= 0 || slow) {
      SparseMatrix J = model_.tangent(x);
      if (beta_ > 0) J += (beta_ * dvdx) * K0_;
      const double shift = c / (dt * dt) + alpha_ * dvdx;
      if (mg_) {
        if (!J_) J_ = std::make_shared<RowMajorMatrix>();
        rs_.extract_ff_rows_into(J, *J_);
        for (int i = 0; i < rs_.num_free(); ++i) J_->coeffRef(i, i) += Mfree_(i) * shift;
        mg_->factor_unsymmetric(J_);
      } else {
        SparseMatrix Jff = rs_.extract_ff(J);
        for (int i = 0; i < rs_.num_free(); ++i) Jff.coeffRef(i, i) += Mfree_(i) * shift;
        lin_->factor(Jff, scheme + " " + where);
      }
      have_factor_ = true;
      ++factorizations_;
    }
    r_prev = rn;
    if (mg_) {
      Eigen::VectorXd dxf;
      // Inexact Newton: gmres_tol, or looser where half the Newton tolerance suffices.
      const double gtol = std::min(0.5, std::max(o.gmres_tol, 0.5 * o.rtol * scale / rn));
      const int gi = gmres(
          *J_, r, [&](const Eigen::VectorXd& v) { return mg_->solve(v); }, gtol,
          o.gmres_max_iterations, o.gmres_restart, false, dxf);
      if (gi < 0)
        throw SolverError(o.caller + ": " + scheme + " " + where +
                          ": GMRES with the lattice multigrid did not reach " +
                          std::to_string(gtol) + " in " +
                          std::to_string(o.gmres_max_iterations) + " iterations");
      linear_iterations_ += gi;
      x -= rs_.scatter(dxf);
    } else {
      x -= rs_.scatter(lin_->solve(r, scheme + " " + where));
    }
    ++step_iterations_;
    ++newton_iterations_;
  }
  if (!conv)
    throw SolverError(o.caller + ": " + scheme + " " + where + ": Newton did not converge in " +
                      std::to_string(o.max_iterations) + " iterations" + o.newton_hint);
  return R;
}

std::string TimeLoop::linear_solver() const {
  if (mg_) return "lattice-mg-gmres";
  return lin_ ? lin_->name() : "explicit";
}

int TimeLoop::run(int steps, const StepHooks& hooks) const {
  bool go = hooks.report(0, 0.0);
  if (hooks.start) hooks.start();
  int step = 0;
  for (step = 1; go && step <= steps; ++step) {
    const double t1 = step * dt_;
    hooks.advance(step, t1);
    go = hooks.report(step, t1);
  }
  return step - 1;
}

}  // namespace detail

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
  const bool expl =
      opt.integrator != Integrator::implicit_euler && opt.integrator != Integrator::newmark;
  DynamicsResult res;
  const Eigen::VectorXd& X = model.rest_positions();
  detail::DofMasses masses = detail::dof_masses(model, rs, "simulate");
  res.stable_dt = stable_time_step(model, su.fixed, opt.alpha, opt.beta);
  double dt = opt.dt;
  if (dt == 0) {
    if (!expl) throw InputError("simulate: an implicit scheme needs an explicit dt > 0");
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
  detail::TimeLoop loop(model, rs, std::move(masses), dt, opt.alpha, opt.beta);
  const Eigen::VectorXd& Mv = loop.M();
  if (!expl) {
    detail::ImplicitEulerOptions io;
    io.linear = opt.linear;
    io.max_iterations = opt.newton_max_iterations;
    io.rtol = opt.newton_rtol;
    io.reuse_factor_rate = opt.reuse_factor_rate;
    io.caller = "simulate";
    loop.use_implicit_euler(std::move(io));
  }
  // Fixed DOFs held at X + u_D with zero velocity.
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
  // Energy scale for the blow-up guard: rest bounding-box diagonal times |f_ext|.
  double extent = 0;
  if (n > 0) {
    const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> P(X.data(), 3, n / 3);
    extent = (P.rowwise().maxCoeff() - P.rowwise().minCoeff()).norm();
  }
  double e0 = 0, e_scale = 0;
  detail::StepHooks hooks;
  hooks.report = [&](int step, double t) {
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
  Eigen::VectorXd a;
  hooks.start = [&] { a = loop.accel(x, v, f_ext); };  // a(0), for velocity Verlet and Newmark
  hooks.advance = [&](int step, double) {
    switch (opt.integrator) {
      case Integrator::symplectic_euler:
        v += dt * loop.accel(x, v, f_ext);
        x += dt * v;
        break;
      case Integrator::velocity_verlet: {
        const Eigen::VectorXd vh = v + 0.5 * dt * a;
        x += dt * vh;
        a = loop.accel(x, vh, f_ext);
        v = vh + 0.5 * dt * a;
        break;
      }
      case Integrator::implicit_euler: {
        // Newton per step (TimeLoop::implicit_euler); the fixed DOFs keep their values.
        const Eigen::VectorXd xo = x, vo = v;
        loop.implicit_euler(
            x, xo, vo, f_ext,
            [&](Eigen::VectorXd& y) {
              for (int d : su.fixed) y(d) = xo(d);
            },
            "step " + std::to_string(step));
        v = mask((x - xo) / dt);
        break;
      }
      case Integrator::newmark: {
        // Average acceleration (trapezoidal rule): unconditionally stable, no numerical
        // damping; conserves the energy of a linear undamped system exactly.
        const Eigen::VectorXd xo = x, vo = v, ao = a;
        loop.implicit_euler(
            x, xo, vo, f_ext,
            [&](Eigen::VectorXd& y) {
              for (int d : su.fixed) y(d) = xo(d);
            },
            "step " + std::to_string(step), &ao);
        a = mask(4 * (x - xo - dt * vo) / (dt * dt) - ao);
        v = mask(vo + 0.5 * dt * (ao + a));
        break;
      }
    }
  };
  res.steps = loop.run(opt.steps, hooks);
  res.time = res.steps * dt;
  res.x = x;
  res.v = v;
  res.newton_iterations = static_cast<int>(loop.newton_iterations());
  res.factorizations = static_cast<int>(loop.factorizations());
  res.linear_iterations = loop.linear_iterations();
  res.linear_solver = loop.linear_solver();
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
