// The linear solve and the globalisation of one Newton iteration of solve_static.
#include "solvers/static_phases.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include "solvers/gmres.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::mss::static_phases {

namespace {

/// Tangents up to this many nonzeros (200 MB) stay allocated between quasi-Newton iterations;
/// larger ones are freed after each extraction, as the memory of large solves is the limit.
constexpr long long kKeptTangentNonzeros = 1LL << 24;

double abs_max(const SparseMatrix& K) {
  double m = 0;
  for (Eigen::Index k = 0; k < K.nonZeros(); ++k) m = std::max(m, std::abs(K.valuePtr()[k]));
  return m;
}

/// |r| at the free DOFs of x, or Inf with the cause in *why if it cannot be evaluated.
double safe_norm(ForceModel& model, const ReducedSystem& rs, const Eigen::VectorXd& x,
                 const Eigen::VectorXd& f, std::string* why) {
  try {
    const Eigen::VectorXd r = rs.gather(model.forces(x) + f);
    const double n = r.norm();
    if (std::isfinite(n)) return n;
    *why = "the residual is NaN or Inf";
  } catch (const SolverError& e) {
    *why = e.what();
  }
  return std::numeric_limits<double>::infinity();
}

// ---- Linear solve of one iteration ------------------------------------------------------------

/// st.rows := the reduced tangent at st.x (in place when the pattern is kept, the return value).
bool assemble_rows(StaticSolve& st) {
  if (!st.rows) st.rows = std::make_shared<RowMajorMatrix>();
  st.model.tangent_into(st.x, st.tangent_buffer);
  st.kmax = abs_max(st.tangent_buffer);
  const bool pattern_kept = st.rs.extract_ff_rows_into(st.tangent_buffer, *st.rows);
  // swap, not assignment: Eigen 3.4 copy-assigns an empty matrix and keeps the buffer.
  if (st.tangent_buffer.nonZeros() > kKeptTangentNonzeros) SparseMatrix().swap(st.tangent_buffer);
  return pattern_kept;
}

/// The quasi-Newton preconditioner: the symmetric part of st.rows factored (sym, or opt.external
/// reading the rows; opt.external's factor_unsymmetric for an unsymmetric tangent) if there is
/// none yet, GMRES needed many iterations, or the rows an external
/// solver reads were rebuilt with another pattern.
void refresh_preconditioner(StaticSolve& st, const LoadStep& ls, bool pattern_kept) {
  if (!st.sym_factored || st.refactor_due || (st.external_reads_rows && !pattern_kept)) {
    if (st.opt.linear == LinearSolver::external) {
      if (st.model.symmetric_tangent())
        st.opt.external->factor_symmetric_part(st.rows);
      else
        st.opt.external->factor_unsymmetric(st.rows);
      st.external_reads_rows = true;
    } else {
      const RowMajorMatrix& Ar = *st.rows;
      st.sym->factor(symmetric_part(Ar), where(ls));
    }
    st.sym_factored = true;
    ++st.res.factorizations;
  }
  st.refactor_due = false;
}

/// GMRES relative tolerance: 1e-8, or the Eisenstat-Walker forcing term (choice 2, gamma 0.9,
/// alpha 2, with its safeguard; SIAM J. Sci. Comput. 17, 1996) when gmres_forcing_start > 0,
/// at most 0.1, no tighter than half the tolerance asks nor than 1e-8.
double gmres_tolerance(const StaticOptions& opt, LoadStep& ls, const Residual& rr) {
  double gmres_tol = 1e-8;
  if (opt.gmres_forcing_start > 0) {
    if (ls.hist.size() >= 2) {
      const double ratio = rr.rn / ls.hist[ls.hist.size() - 2];
      const double prev = ls.eta;
      ls.eta = 0.9 * ratio * ratio;
      if (0.9 * prev * prev > 0.1) ls.eta = std::max(ls.eta, 0.9 * prev * prev);
    }
    ls.eta = std::min(ls.eta, 0.1);
    gmres_tol = std::max({ls.eta, 0.5 * (opt.rtol * rr.ref + opt.atol) / rr.rn, 1e-8});
  }
  return gmres_tol;
}

/// Inexact Newton (LinearSolver::symmetrized, model.md section 4): GMRES on the exact reduced
/// tangent, right-preconditioned by the symmetric part (its factor, or opt.external; flexible
/// GMRES for an inner iterative solve). nullopt on a SolverError (e.g. an indefinite symmetric
/// part).
std::optional<Eigen::VectorXd> quasi_newton_step(StaticSolve& st, LoadStep& ls,
                                                 const Residual& rr) {
  const StaticOptions& opt = st.opt;
  const bool ext = opt.linear == LinearSolver::external;
  const bool pattern_kept = assemble_rows(st);
  const RowMajorMatrix& Ar = *st.rows;
  try {
    refresh_preconditioner(st, ls, pattern_kept);
    const std::string w = where(ls);
    Eigen::VectorXd dxf;
    const bool flexible = ext && !opt.external->is_linear();
    const double tol = gmres_tolerance(opt, ls, rr);
    const int gi = detail::gmres(
        Ar, rr.r,
        [&](const Eigen::VectorXd& v) {
          if (!ext) return st.sym->solve(v, w);
          Eigen::VectorXd z = opt.external->solve(v);
          st.res.linear_iterations += opt.external->last_iterations();
          return z;
        },
        tol, opt.gmres_max_iterations, opt.gmres_restart, flexible, dxf);
    if (gi < 0) throw SolverError("GMRES did not converge");
    st.res.linear_iterations += gi;
    st.refactor_due = gi > opt.gmres_refactor_iterations;
    return st.rs.scatter(dxf);
  } catch (const SolverError&) {
    return std::nullopt;
  }
}

/// Newton step with the exact reduced tangent (lin: CHOLMOD, UMFPACK, iterative, pinv).
Eigen::VectorXd exact_newton_step(StaticSolve& st, const LoadStep& ls, const Eigen::VectorXd& r) {
  const SparseMatrix K = st.model.tangent(st.x);
  st.kmax = abs_max(K);
  st.lin->factor(st.rs.extract_ff(K), where(ls));
  st.exact_factored = true;
  ++st.res.factorizations;
  return st.rs.scatter(st.lin->solve(r, where(ls)));
}

// ---- Globalisation ----------------------------------------------------------------------------

/// The trials of one line search.
struct Trials {
  double alpha = 1;                                       ///< step length taken, fraction of dx
  double best = std::numeric_limits<double>::infinity();  ///< smallest trial |r|, N
  double best_alpha = 0;                                  ///< its step length
  std::string why;  ///< why the last unevaluable trial residual failed
};

/// The full step under the watchdog (Chamberlain, Powell, Lemarechal and Pedersen, Math. Prog.
/// Study 16, 1982; Nocedal and Wright, section 15.6): accepted on sufficient decrease against
/// the watched point (if any), or as the first step of a load step raising |r| at most
/// watchdog_growth times, which is then watched. A watched point the step does not improve on
/// is restored (x, dx, rn) for backtracking along its direction. True if accepted.
bool full_step(StaticSolve& st, LoadStep& ls, double& rn, Eigen::VectorXd& dx, Trials& t) {
  const double rt = safe_norm(st.model, st.rs, st.x + dx, ls.f, &t.why);
  const double r_ref = ls.watch ? ls.watch->rn : rn;
  if (rt <= (1 - 1e-4) * r_ref) {
    ls.watch.reset();
    return true;
  }
  if (ls.watch) {
    st.x = ls.watch->x;
    dx = ls.watch->dx;
    rn = ls.watch->rn;
    t.best = ls.watch->rt;
    t.best_alpha = 1;
    ls.watch.reset();
    return false;
  }
  if (st.opt.watchdog_growth > 1 && ls.newton_steps == 0 && std::isfinite(rt) &&
      rt <= st.opt.watchdog_growth * rn) {
    ls.watch = Watch{st.x, dx, rn, rt};
    return true;
  }
  if (rt < t.best) {
    t.best = rt;
    t.best_alpha = 1;
  }
  return false;
}

/// Up to line_search_max halvings of alpha with the Armijo test |r| <= (1 - 1e-4 alpha) rn.
bool backtrack(StaticSolve& st, const LoadStep& ls, double rn, const Eigen::VectorXd& dx,
               Trials& t) {
  for (int k = 1; k <= st.opt.line_search_max; ++k) {
    t.alpha *= 0.5;
    const double rt = safe_norm(st.model, st.rs, st.x + t.alpha * dx, ls.f, &t.why);
    if (rt < t.best) {
      t.best = rt;
      t.best_alpha = t.alpha;
    }
    if (rt <= (1 - 1e-4 * t.alpha) * rn) return true;
  }
  return false;
}

/// No decrease found: converged at the round-off floor of the force evaluation
/// (k (l - L0) cancels to ~eps k |x|), the exact tangent instead of a quasi-Newton step that
/// gave no descent, or the best trial step (t.alpha) unless every trial failed (diverged) or
/// the searches stagnated.
Globalised no_decrease(StaticSolve& st, LoadStep& ls, double rn, Trials& t) {
  const double floor = 1e3 * std::numeric_limits<double>::epsilon() * st.kmax *
                       std::max(1.0, st.x.cwiseAbs().maxCoeff()) *
                       std::sqrt(1.0 * st.rs.num_free());
  if (rn <= floor) {
    st.res.converged_at_roundoff = true;
    return Globalised::roundoff;
  }
  if (st.quasi_newton) {
    st.quasi_newton = false;
    return Globalised::retry;
  }
  if (!std::isfinite(t.best)) {
    throw SolverError("solve_static: " + where(ls) + ": every line-search trial step failed (" +
                      t.why + "): diverged");
  }
  if (++ls.stagnant > st.opt.max_stagnant) {
    throw SolverError("solve_static: " + where(ls) +
                      ": stagnated (the line search found no decrease of the residual " +
                      std::to_string(rn) + " N in " + std::to_string(ls.stagnant) +
                      " consecutive iterations)");
  }
  t.alpha = t.best_alpha;
  return Globalised::stepped;
}

}  // namespace

std::string where(const LoadStep& ls) {
  std::ostringstream os;
  os << "load step " << ls.s << "/" << ls.steps << ", iteration " << ls.it;
  return os.str();
}

void predictor(StaticSolve& st, LoadStep& ls, const Eigen::VectorXd& dD) {
  const SparseMatrix K = st.model.tangent(st.x);
  st.kmax = abs_max(K);
  Eigen::VectorXd b = st.rs.gather(st.model.forces(st.x) + ls.f) - st.rs.extract_fd(K) * dD;
  Eigen::VectorXd dx;
  if (st.quasi_newton) {
    st.sym->factor(symmetric_part(st.rs.extract_ff(K)), where(ls));
    st.sym_factored = true;
    st.external_reads_rows = false;
    dx = st.sym->solve(b, where(ls));
  } else {
    st.lin->factor(st.rs.extract_ff(K), where(ls));
    st.exact_factored = true;
    dx = st.lin->solve(b, where(ls));
  }
  ++st.res.factorizations;
  st.x += st.rs.scatter(dx);
  for (size_t i = 0; i < st.fixed.size(); ++i)
    st.x(st.fixed[i]) += dD(static_cast<Eigen::Index>(i));
  ++ls.it;
}

Eigen::VectorXd newton_step(StaticSolve& st, LoadStep& ls, const Residual& rr) {
  Eigen::VectorXd dx;
  if (st.quasi_newton) {
    if (std::optional<Eigen::VectorXd> q = quasi_newton_step(st, ls, rr))
      dx = std::move(*q);
    else
      st.quasi_newton = false;
  }
  if (!st.quasi_newton) dx = exact_newton_step(st, ls, rr.r);
  if (!dx.allFinite()) {
    throw SolverError("solve_static: " + where(ls) +
                      ": the Newton step is NaN or Inf (singular tangent)");
  }
  return dx;
}

Globalised line_search(StaticSolve& st, LoadStep& ls, double rn, Eigen::VectorXd& dx) {
  Trials t;
  bool ok = full_step(st, ls, rn, dx, t);
  if (!ok) ok = backtrack(st, ls, rn, dx, t);
  if (ok) {
    ls.stagnant = 0;
  } else if (const Globalised g = no_decrease(st, ls, rn, t); g != Globalised::stepped) {
    return g;
  }
  st.x += t.alpha * dx;
  ++ls.newton_steps;
  return Globalised::stepped;
}

}  // namespace mssfem::mss::static_phases
