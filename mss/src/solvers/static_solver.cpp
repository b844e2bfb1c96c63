// Newton-Raphson with load stepping, line search and Dirichlet elimination: the setup,
// load steps and result of solve_static; the linear solve and line search of one iteration are
// in static_phases.cpp.
#include "mssfem/mss/solvers/static_solver.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modes.hpp"
#include "mssfem/mss/solvers/reduced.hpp"
#include "lattice/multigrid_choice.hpp"
#include "solvers/static_phases.hpp"

namespace mssfem::mss {

namespace static_phases {

StaticSolve::StaticSolve(ForceModel& model_in, const Eigen::VectorXd& f_ext_in,
                         const StaticOptions& opt_in, Constraints constraints)
    : model(model_in),
      f_ext(f_ext_in),
      opt(opt_in),
      fixed(std::move(constraints.fixed)),
      uD(std::move(constraints.uD)),
      rs(model_in.num_dofs(), fixed),
      x(model_in.rest_positions()) {}

namespace {

/// The DOFs solve_static eliminates: the Dirichlet ones and a planar model's z.
std::vector<int> eliminated_dofs(const ForceModel& model, const std::map<int, double>& dirichlet) {
  const int n = model.num_dofs();
  std::map<int, double> d = dirichlet;
  if (model.planar())
    for (int i = 0; i < model.num_nodes(); ++i) d.emplace(3 * i + 2, 0.0);
  std::vector<int> fixed;
  for (const auto& kv : d)
    if (kv.first >= 0 && kv.first < n) fixed.push_back(kv.first);  // others: InputError later
  return fixed;
}

/// The lattice multigrid of the eliminated DOFs for LinearSolver::multigrid, and for
/// `automatic` from multigrid_min_dofs (and symmetrized_min_dofs) free DOFs; else null.
std::shared_ptr<ExternalLinearSolver> lattice_multigrid(const ForceModel& model,
                                                        const std::map<int, double>& dirichlet,
                                                        const StaticOptions& opt) {
  if (opt.linear != LinearSolver::multigrid && opt.linear != LinearSolver::automatic)
    return nullptr;
  const int min_free =
      opt.multigrid_min_dofs > 0 ? std::max(opt.multigrid_min_dofs, opt.symmetrized_min_dofs) : 0;
  return detail::choose_lattice_multigrid(model, eliminated_dofs(model, dirichlet), opt.linear,
                                          min_free, opt.multigrid);
}

/// The input checks (InputError) and the eliminated DOFs: the Dirichlet set plus a planar
/// model's z DOFs, with their prescribed values.
Constraints setup_system(const ForceModel& model, const Eigen::VectorXd& f_ext,
                         const std::map<int, double>& dirichlet_in, const StaticOptions& opt) {
  const int n = model.num_dofs();
  if (f_ext.size() != n) {
    throw InputError("solve_static: load vector has " + std::to_string(f_ext.size()) +
                     " entries, expected " + std::to_string(n));
  }
  if (opt.load_steps < 1 || opt.max_iterations < 1 || !(opt.rtol > 0)) {
    throw InputError("solve_static: load_steps and max_iterations must be >= 1 and rtol > 0");
  }
  if (!f_ext.allFinite()) throw InputError("solve_static: load vector is not finite");
  std::map<int, double> dirichlet = dirichlet_in;
  if (model.planar())
    for (int i = 0; i < model.num_nodes(); ++i) dirichlet.emplace(3 * i + 2, 0.0);
  Constraints c{{}, Eigen::VectorXd(static_cast<Eigen::Index>(dirichlet.size()))};
  for (const auto& [dof, val] : dirichlet) {
    if (dof < 0 || dof >= n)
      throw InputError("solve_static: Dirichlet dof " + std::to_string(dof) + " out of range");
    if (!std::isfinite(val))
      throw InputError("solve_static: Dirichlet value at dof " + std::to_string(dof) +
                       " is not finite");
    c.uD(static_cast<Eigen::Index>(c.fixed.size())) = val;
    c.fixed.push_back(dof);
  }
  return c;
}

/// Zero-energy modes of the reduced rest tangent (model.md section 5), counted up to
/// max_dense_dofs free DOFs. A singular tangent fails under SingularPolicy::fail or when the
/// load (with the prescribed-displacement coupling) is not orthogonal to the left null space;
/// otherwise true: minimum-norm (pseudo-inverse) steps.
bool check_zero_modes(StaticSolve& st) {
  const StaticOptions& opt = st.opt;
  if (!(st.rs.num_free() > 0 && st.rs.num_free() <= opt.max_dense_dofs)) return false;
  st.model.set_load_scale(0.0);
  const ZeroModeReport rep =
      count_zero_energy_modes(st.model, st.fixed, &st.x, 1e-9, opt.max_dense_dofs);
  st.res.zero_energy_modes = rep.zero_energy_modes;
  if (!(rep.nullity > 0)) return false;
  std::ostringstream os;
  os << "solve_static: the reduced rest stiffness is singular: " << rep.zero_energy_modes
     << " zero-energy (twist) mode(s) and " << rep.rigid_modes
     << " rigid-body mode(s) not removed by the Dirichlet set";
  if (opt.singular == SingularPolicy::fail) throw SolverError(os.str());
  const SparseMatrix K0 = st.model.tangent(st.x);
  Eigen::VectorXd b = st.rs.gather(st.f_ext);
  if (st.uD.size() > 0) b -= st.rs.extract_fd(K0) * st.uD;
  const double along = (rep.left_null.transpose() * b).norm();
  if (along > 1e-8 * std::max(b.norm(), 1e-300)) {
    os << "; the load is not orthogonal to them (component " << along << " of " << b.norm()
       << "), so no equilibrium exists: constrain the mechanism";
    throw SolverError(os.str());
  }
  st.res.singular = true;
  return true;
}

/// The exact-tangent solver (the pseudo-inverse if singular) and, for LinearSolver::symmetrized
/// / external or `automatic` on an unsymmetric tangent with >= symmetrized_min_dofs free DOFs,
/// the symmetric-part solver of the quasi-Newton iteration.
void setup_linear_solvers(StaticSolve& st, bool use_pinv) {
  const StaticOptions& opt = st.opt;
  if (use_pinv) {
    st.lin = std::make_unique<LinearSolve>(LinearSolver::automatic, opt, true);
  } else {
    st.lin = std::make_unique<LinearSolve>(
        opt.linear == LinearSolver::external ? LinearSolver::umfpack : opt.linear, opt, false);
  }
  st.quasi_newton =
      !use_pinv &&
      (opt.linear == LinearSolver::symmetrized || opt.linear == LinearSolver::external ||
       (opt.linear == LinearSolver::automatic && !st.model.symmetric_tangent() &&
        st.rs.num_free() >= opt.symmetrized_min_dofs));
  if (st.quasi_newton)
    st.sym = std::make_unique<LinearSolve>(
        opt.linear == LinearSolver::external ? LinearSolver::external : LinearSolver::symmetrized,
        opt, false);
}

/// The residual at st.x; SolverError if the forces fail or it is NaN or Inf.
Residual evaluate_residual(StaticSolve& st, const LoadStep& ls) {
  Eigen::VectorXd R;
  try {
    R = st.model.forces(st.x) + ls.f;
  } catch (const SolverError& e) {
    throw SolverError("solve_static: " + where(ls) + ": " + e.what());
  }
  Residual rr;
  rr.r = st.rs.gather(R);
  rr.rn = rr.r.norm();
  if (!std::isfinite(rr.rn)) {
    throw SolverError("solve_static: " + where(ls) + ": the residual is NaN or Inf (diverged)");
  }
  rr.ref = ls.f.norm() + st.rs.gather_fixed(R).norm();
  return rr;
}

/// Records |r| and tests it: true at |r| <= rtol ref + atol; SolverError above
/// divergence_factor times the first residual (or its reference) and after max_iterations
/// (four times that once quasi-Newton steps were taken without the exact tangent).
bool converged(const StaticSolve& st, LoadStep& ls, const Residual& rr) {
  const StaticOptions& opt = st.opt;
  ls.hist.push_back(rr.rn);
  if (ls.r_first < 0) ls.r_first = std::max(rr.rn, rr.ref);
  if (rr.rn <= opt.rtol * rr.ref + opt.atol) return true;
  if (rr.rn > opt.divergence_factor * std::max(ls.r_first, 1e-300)) {
    throw SolverError("solve_static: " + where(ls) + ": diverged (residual " +
                      std::to_string(rr.rn) + " N grew above " +
                      std::to_string(opt.divergence_factor) + " times its initial value)");
  }
  const int max_it =
      opt.max_iterations * (st.quasi_newton || (st.sym_factored && !st.exact_factored) ? 4 : 1);
  if (ls.it >= max_it) {
    std::ostringstream os;
    os << "solve_static: load step " << ls.s << "/" << ls.steps << ": no convergence in " << max_it
       << " iterations (residual " << rr.rn << " N, tolerance " << opt.rtol * rr.ref + opt.atol
       << " N); try more load steps";
    throw SolverError(os.str());
  }
  return false;
}

/// One Newton iteration: residual and tests, Newton step, line search. True when converged.
bool newton_iteration(StaticSolve& st, LoadStep& ls) {
  const Residual rr = evaluate_residual(st, ls);
  if (converged(st, ls, rr)) return true;
  Eigen::VectorXd dx = newton_step(st, ls, rr);
  return line_search(st, ls, rr.rn, dx) == Globalised::roundoff;
}

/// Load step s of opt.load_steps: loads and prescribed displacements at lambda = s / steps,
/// the predictor of the prescribed-displacement increment, then Newton to convergence.
/// Returns lambda.
double solve_load_step(StaticSolve& st, int s, double lambda_prev) {
  LoadStep ls;
  ls.s = s;
  ls.steps = st.opt.load_steps;
  ls.lambda = static_cast<double>(s) / ls.steps;
  st.model.set_load_scale(ls.lambda);
  ls.f = ls.lambda * st.f_ext;
  ls.eta = st.opt.gmres_forcing_start;
  const Eigen::VectorXd dD = (ls.lambda - lambda_prev) * st.uD;
  if (dD.size() > 0 && dD.cwiseAbs().maxCoeff() > 0) predictor(st, ls, dD);
  while (!newton_iteration(st, ls)) ++ls.it;
  st.res.iterations.push_back(ls.it);
  st.res.residuals.push_back(std::move(ls.hist));
  return ls.lambda;
}

/// The solver names used, the final positions and displacements and the reactions at the
/// fixed DOFs.
StaticResult output_results(StaticSolve& st) {
  const StaticOptions& opt = st.opt;
  StaticResult& res = st.res;
  const std::string qname = opt.linear == LinearSolver::external && opt.external
                                ? opt.external->name()
                                : (st.sym ? st.sym->name() : "");
  // GMRES preconditioned by the tangent's own V-cycle, or by its symmetric part's.
  const std::string how = opt.linear == LinearSolver::external && opt.external &&
                                  opt.external->preconditions_unsymmetric() &&
                                  !st.model.symmetric_tangent()
                              ? "-gmres"
                              : "-symmetrized";
  if (st.sym_factored && !st.exact_factored) {
    res.linear_solver = qname + how;
  } else if (st.sym_factored) {
    res.linear_solver = qname + how + "+" + st.lin->name();
  } else {
    res.linear_solver = st.lin->name();
  }
  res.x = st.x;
  res.displacements = unflatten(st.x - st.model.rest_positions());
  Eigen::VectorXd R = st.model.forces(st.x) + st.f_ext;
  res.reactions = Eigen::VectorXd::Zero(st.model.num_dofs());
  for (int d : st.fixed) res.reactions(d) = R(d);
  return std::move(res);
}

}  // namespace
}  // namespace static_phases

StaticResult solve_static(ForceModel& model, const Eigen::VectorXd& f_ext,
                          const std::map<int, double>& dirichlet, const StaticOptions& opt) {
  namespace sp = static_phases;
  if (std::shared_ptr<ExternalLinearSolver> mg = sp::lattice_multigrid(model, dirichlet, opt)) {
    StaticOptions o = opt;
    o.linear = LinearSolver::external;
    o.external = std::move(mg);
    // The unsymmetric tangent's own V-cycle is rebuilt at every iteration (see
    // gmres_refactor_iterations).
    if (opt.multigrid.unsymmetric && !model.symmetric_tangent()) o.gmres_refactor_iterations = 0;
    return solve_static(model, f_ext, dirichlet, o);
  }
  sp::StaticSolve st(model, f_ext, opt, sp::setup_system(model, f_ext, dirichlet, opt));
  sp::setup_linear_solvers(st, sp::check_zero_modes(st));
  double lambda = 0;  // load factor of the last converged load step
  for (int s = 1; s <= opt.load_steps; ++s) lambda = sp::solve_load_step(st, s, lambda);
  return sp::output_results(st);
}

StaticResult solve_linear_response(const ForceModel& model, const Eigen::VectorXd& f_ext,
                                   const std::map<int, double>& dirichlet) {
  const Eigen::VectorXd& X = model.rest_positions();
  const int n = static_cast<int>(X.size());
  if (f_ext.size() != n)
    throw InputError("solve_linear_response: f_ext has " + std::to_string(f_ext.size()) +
                     " entries for " + std::to_string(n) + " DOFs");
  std::vector<int> fixed;
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  for (const auto& [dof, v] : dirichlet) {
    if (dof < 0 || dof >= n)
      throw InputError("solve_linear_response: Dirichlet DOF " + std::to_string(dof) +
                       " outside [0, " + std::to_string(n) + ")");
    fixed.push_back(dof);
    u[dof] = v;
  }
  fixed = with_planar_dofs(model, fixed);
  const ReducedSystem rs(n, fixed);
  const SparseMatrix K = model.tangent(X);
  const SparseMatrix Kff = rs.extract_ff(K);
  // K_ff u_f = f_f - K_fd u_d
  const Eigen::VectorXd b = rs.gather(f_ext) - rs.extract_fd(K) * rs.gather_fixed(u);
  const bool symmetric = model.symmetric_tangent() || numerically_symmetric(Kff);
  LinearSolve solver(symmetric ? LinearSolver::cholmod : LinearSolver::umfpack, StaticOptions{},
                     false);
  Eigen::VectorXd uf;
  try {
    solver.factor(Kff, "linear response");
    uf = solver.solve(b, "linear response");
  } catch (const SolverError& e) {
    throw SolverError(std::string("linear response: the rest tangent is singular or cannot be "
                                  "factored (zero-energy modes?): ") +
                      e.what());
  }
  const double rel = (Kff * uf - b).norm() / std::max(b.norm(), 1e-300);
  if (!uf.allFinite() || !(rel <= 1e-8)) {
    std::ostringstream msg;
    msg << "linear response: the rest tangent is singular (relative residual " << rel
        << " after the direct solve): the model has zero-energy modes the Dirichlet conditions "
           "do not fix (model.md section 5)";
    throw SolverError(msg.str());
  }
  u += rs.scatter(uf);
  StaticResult r;
  r.x = X + u;
  r.displacements = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>>(
      u.data(), n / 3, 3);
  r.reactions = f_ext - K * u;
  for (int d : rs.free_dofs()) r.reactions[d] = 0;
  r.iterations = {0};
  r.linear_solver = solver.name();
  r.factorizations = 1;
  return r;
}

StaticResult solve_static(const mesh::Problem& problem, const ModelOptions& mopt,
                          const StaticOptions& opt) {
  mesh::validate(problem);
  auto model = make_model(problem, mopt);  // rule `applied`: the problem's F_i
  // consistent_nodal_loads cannot throw on a validated problem: make_model's errors are unchanged.
  const Eigen::MatrixX3d loads = mesh::consistent_nodal_loads(problem);
  return solve_static(*model, flatten(loads), mesh::dirichlet_dofs(problem), opt);
}

}  // namespace mssfem::mss
