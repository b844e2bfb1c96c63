// Newton on one implicit step (implicit_newton.hpp): modified Newton with factor reuse, exact
// (CHOLMOD, UMFPACK) or inexact (lattice multigrid GMRES) updates.
#include "dynamics/implicit_newton.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "lattice/multigrid_choice.hpp"
#include "mssfem/mesh/error.hpp"
#include "solvers/gmres.hpp"

namespace mssfem::mss::detail {

NewtonOptions newton_options(const MovingBody& body, const DynamicsOptions& opt) {
  NewtonOptions o;
  o.linear = opt.linear;
  o.max_iterations = opt.newton_max_iterations;
  o.rtol = opt.newton_rtol;
  o.reuse_factor_rate = opt.reuse_factor_rate;
  if (opt.newton_roundoff_floor) o.r_floor = body.roundoff_floor();
  o.newton_hint =
      body.moving() ? " (reduce the time step or the drag speed)" : " (reduce the time step)";
  return o;
}

ImplicitNewton::ImplicitNewton(const MovingBody& body, NewtonOptions opt)
    : body_(body), opt_(std::move(opt)) {
  try {
    mg_ = choose_lattice_multigrid(body.model(), body.fixed(), opt_.linear, opt_.multigrid_min_dofs,
                                   opt_.multigrid);
  } catch (const InputError& e) {
    throw InputError(std::string("simulate: ") + e.what());
  }
  if (!mg_) lin_ = std::make_unique<LinearSolve>(opt_.linear, StaticOptions{}, false);
}

ImplicitNewton::~ImplicitNewton() = default;

Eigen::VectorXd ImplicitNewton::solve(Eigen::VectorXd& x, const Eigen::VectorXd& xo,
                                      const Eigen::VectorXd& vo, const Eigen::VectorXd& f1,
                                      double t1, const std::string& where,
                                      const Eigen::VectorXd* a0) {
  const NewtonOptions& o = opt_;
  const ReducedSystem& rs = body_.reduced();
  const Eigen::VectorXd& M = body_.M();
  const double dt = body_.dt();
  // Implicit Euler: a1 = (x1 - x0 - dt v0) / dt^2, v1 = (x1 - x0) / dt. Newmark average
  // acceleration (a0 given): a1 = 4 (x1 - x0 - dt v0) / dt^2 - a0, v1 = 2 (x1 - x0) / dt - v0.
  const double c = a0 ? 4.0 : 1.0, dvdx = a0 ? 2 / dt : 1 / dt;
  x = xo + dt * vo;
  if (a0) x += 0.25 * dt * dt * *a0;
  body_.impose(x, t1);
  const std::string what = std::string(a0 ? "Newmark" : "implicit Euler") + " " + where;
  step_iterations_ = 0;
  double r_prev = 0;
  Eigen::VectorXd R;
  for (int it = 0; it <= o.max_iterations; ++it) {
    const Eigen::VectorXd vv =
        a0 ? Eigen::VectorXd(2 * (x - xo) / dt - vo) : Eigen::VectorXd((x - xo) / dt);
    const Eigen::VectorXd fint = body_.model().forces(x);
    Eigen::VectorXd inertia = M.cwiseProduct(c * (x - xo - dt * vo) / (dt * dt));
    if (a0) inertia -= M.cwiseProduct(*a0);
    R = inertia - fint - f1;
    if (body_.damped()) R += body_.damping(vv);
    const Eigen::VectorXd r = rs.gather(R);
    const double rn = r.norm();
    // Scale: the sizes of the terms that balance (inertia, internal and external forces).
    const double scale =
        rs.gather(inertia).norm() + rs.gather(fint).norm() + rs.gather(f1).norm() + 1e-300;
    if (!std::isfinite(rn))
      throw SolverError("simulate: " + what +
                        ": residual is NaN or Inf (inverted brick? reduce the time step)");
    if (rn <= o.rtol * scale || rn <= o.r_floor) return R;
    if (it == o.max_iterations) break;
    // Modified Newton: keep the factor while it contracts the residual fast enough.
    const bool slow = it > 0 && rn > o.reuse_factor_rate * r_prev;
    if (!have_factor_ || o.reuse_factor_rate <= 0 || slow) refactor(x, c, dvdx, what);
    r_prev = rn;
    update(x, r, rn, scale, what);
    ++step_iterations_;
    ++newton_iterations_;
  }
  throw SolverError("simulate: " + what + ": Newton did not converge in " +
                    std::to_string(o.max_iterations) + " iterations" + o.newton_hint);
}

void ImplicitNewton::refactor(const Eigen::VectorXd& x, double c, double dvdx,
                              const std::string& what) {
  const ReducedSystem& rs = body_.reduced();
  const Eigen::VectorXd& Mfree = body_.M_free();
  const double dt = body_.dt();
  SparseMatrix J = body_.model().tangent(x);
  if (body_.beta() > 0) J += (body_.beta() * dvdx) * body_.rest_tangent();
  const double shift = c / (dt * dt) + body_.alpha() * dvdx;
  if (mg_) {
    if (!J_) J_ = std::make_shared<RowMajorMatrix>();
    rs.extract_ff_rows_into(J, *J_);
    for (int i = 0; i < rs.num_free(); ++i) J_->coeffRef(i, i) += Mfree(i) * shift;
    mg_->factor_unsymmetric(J_);
  } else {
    SparseMatrix Jff = rs.extract_ff(J);
    for (int i = 0; i < rs.num_free(); ++i) Jff.coeffRef(i, i) += Mfree(i) * shift;
    lin_->factor(Jff, what);
  }
  have_factor_ = true;
  ++factorizations_;
}

void ImplicitNewton::update(Eigen::VectorXd& x, const Eigen::VectorXd& r, double rn, double scale,
                            const std::string& what) {
  const NewtonOptions& o = opt_;
  if (!mg_) {
    x -= body_.reduced().scatter(lin_->solve(r, what));
    return;
  }
  Eigen::VectorXd dxf;
  // Inexact Newton: gmres_tol, or looser where half the Newton tolerance suffices.
  const double gtol = std::min(0.5, std::max(o.gmres_tol, 0.5 * o.rtol * scale / rn));
  const int gi = gmres(
      *J_, r, [&](const Eigen::VectorXd& v) { return mg_->solve(v); }, gtol, o.gmres_max_iterations,
      o.gmres_restart, false, dxf);
  if (gi < 0)
    throw SolverError("simulate: " + what + ": GMRES with the lattice multigrid did not reach " +
                      std::to_string(gtol) + " in " + std::to_string(o.gmres_max_iterations) +
                      " iterations");
  linear_iterations_ += gi;
  x -= body_.reduced().scatter(dxf);
}

std::string ImplicitNewton::linear_solver() const {
  if (mg_) return "lattice-mg-gmres";
  return lin_->name();
}

}  // namespace mssfem::mss::detail
