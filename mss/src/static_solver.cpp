// Newton-Raphson with load stepping, line search and Dirichlet elimination (issue 3).
#include "mssfem/mss/static_solver.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/modes.hpp"
#include "mssfem/mss/multigrid.hpp"
#include "mssfem/mss/reduced.hpp"

namespace mssfem::mss {

LinearSolver parse_linear_solver(const std::string& name) {
  if (name == "automatic" || name == "auto") return LinearSolver::automatic;
  if (name == "cholmod") return LinearSolver::cholmod;
  if (name == "umfpack") return LinearSolver::umfpack;
  if (name == "iterative") return LinearSolver::iterative;
  if (name == "symmetrized") return LinearSolver::symmetrized;
  if (name == "external") return LinearSolver::external;
  if (name == "multigrid") return LinearSolver::multigrid;
  throw InputError("linear solver '" + name +
                   "' is unknown; expected automatic, cholmod, umfpack, iterative, symmetrized, "
                   "external or multigrid");
}

namespace {

std::string where(int step, int steps, int it) {
  std::ostringstream os;
  os << "load step " << step << "/" << steps << ", iteration " << it;
  return os.str();
}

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

/// Tangents up to this many nonzeros (200 MB) stay allocated between quasi-Newton iterations;
/// larger ones are freed after each extraction, as the memory of large solves is the limit.
constexpr long long kKeptTangentNonzeros = 1LL << 24;

/// Right-preconditioned restarted GMRES: A x = b to |b - A x| <= tol |b|; returns iterations
/// (-1 if not converged in maxit). A is in rows: Eigen runs a row-major sparse times dense
/// product on all OpenMP threads, a column-major one on one. flexible: keeps the preconditioned
/// vectors (M may change between calls); otherwise x is updated by M applied once to the Krylov
/// combination, which halves the memory (restart + 1 vectors).
template <class Prec>
int gmres(const RowMajorMatrix& Ar, const Eigen::VectorXd& b, Prec&& M, double tol, int maxit,
          int restart, bool flexible, Eigen::VectorXd& x) {
  const Eigen::Index n = b.size();
  x = Eigen::VectorXd::Zero(n);
  const double bn = b.norm();
  if (bn == 0) return 0;
  int total = 0;
  Eigen::VectorXd r = b;
  while (total < maxit) {
    const double beta = r.norm();
    if (beta <= tol * bn) return total;
    Eigen::MatrixXd V(n, restart + 1), Z(flexible ? n : 0, flexible ? restart : 0);
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(restart + 1, restart);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(restart + 1), cs(restart), sn(restart);
    V.col(0) = r / beta;
    g(0) = beta;
    int k = 0;
    for (; k < restart && total < maxit; ++k, ++total) {
      Eigen::VectorXd z = M(V.col(k).eval());
      Eigen::VectorXd w = Ar * z;
      if (flexible) Z.col(k) = z;
      for (int i = 0; i <= k; ++i) {  // modified Gram-Schmidt
        H(i, k) = w.dot(V.col(i));
        w -= H(i, k) * V.col(i);
      }
      H(k + 1, k) = w.norm();
      if (H(k + 1, k) > 0) V.col(k + 1) = w / H(k + 1, k);
      for (int i = 0; i < k; ++i) {  // apply the previous rotations
        const double t = cs(i) * H(i, k) + sn(i) * H(i + 1, k);
        H(i + 1, k) = -sn(i) * H(i, k) + cs(i) * H(i + 1, k);
        H(i, k) = t;
      }
      const double d = std::hypot(H(k, k), H(k + 1, k));
      cs(k) = H(k, k) / d;
      sn(k) = H(k + 1, k) / d;
      H(k, k) = d;
      H(k + 1, k) = 0;
      g(k + 1) = -sn(k) * g(k);
      g(k) = cs(k) * g(k);
      if (std::abs(g(k + 1)) <= tol * bn) {
        ++k;
        ++total;
        break;
      }
    }
    const Eigen::VectorXd y = H.topLeftCorner(k, k).triangularView<Eigen::Upper>().solve(g.head(k));
    if (flexible)
      x += Z.leftCols(k) * y;
    else
      x += M((V.leftCols(k) * y).eval());
    r = b - Ar * x;
    if (r.norm() <= tol * bn) return total;
  }
  return -1;
}

}  // namespace

StaticResult solve_static(ForceModel& model, const Eigen::VectorXd& f_ext,
                          const std::map<int, double>& dirichlet_in, const StaticOptions& opt) {
  const int n = model.num_dofs();
  if (opt.linear == LinearSolver::multigrid) {
    // The levels see the DOFs eliminated below: the Dirichlet ones and a planar model's z.
    std::map<int, double> d = dirichlet_in;
    if (model.planar())
      for (int i = 0; i < model.num_nodes(); ++i) d.emplace(3 * i + 2, 0.0);
    std::vector<int> fixed;
    for (const auto& kv : d)
      if (kv.first >= 0 && kv.first < n) fixed.push_back(kv.first);  // others: InputError below
    StaticOptions o = opt;
    o.linear = LinearSolver::external;
    o.external = make_lattice_multigrid(unflatten(model.rest_positions()), fixed, opt.multigrid);
    return solve_static(model, f_ext, dirichlet_in, o);
  }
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
  std::vector<int> fixed;
  Eigen::VectorXd uD(static_cast<Eigen::Index>(dirichlet.size()));
  for (const auto& [dof, val] : dirichlet) {
    if (dof < 0 || dof >= n)
      throw InputError("solve_static: Dirichlet dof " + std::to_string(dof) + " out of range");
    if (!std::isfinite(val))
      throw InputError("solve_static: Dirichlet value at dof " + std::to_string(dof) +
                       " is not finite");
    uD(static_cast<Eigen::Index>(fixed.size())) = val;
    fixed.push_back(dof);
  }
  ReducedSystem rs(n, fixed);
  StaticResult res;
  Eigen::VectorXd x = model.rest_positions();

  // Zero-energy modes of the reduced rest tangent (model.md section 5).
  bool use_pinv = false;
  if (rs.num_free() > 0 && rs.num_free() <= opt.max_dense_dofs) {
    model.set_load_scale(0.0);
    const ZeroModeReport rep = count_zero_energy_modes(model, fixed, &x, 1e-9, opt.max_dense_dofs);
    res.zero_energy_modes = rep.zero_energy_modes;
    if (rep.nullity > 0) {
      std::ostringstream os;
      os << "solve_static: the reduced rest stiffness is singular: " << rep.zero_energy_modes
         << " zero-energy (twist) mode(s) and " << rep.rigid_modes
         << " rigid-body mode(s) not removed by the Dirichlet set";
      if (opt.singular == SingularPolicy::fail) throw SolverError(os.str());
      // Solvable only if the load (with the prescribed-displacement coupling) is orthogonal to
      // the left null space.
      const SparseMatrix K0 = model.tangent(x);
      Eigen::VectorXd b = rs.gather(f_ext);
      if (uD.size() > 0) b -= rs.extract_fd(K0) * uD;
      const double along = (rep.left_null.transpose() * b).norm();
      if (along > 1e-8 * std::max(b.norm(), 1e-300)) {
        os << "; the load is not orthogonal to them (component " << along << " of " << b.norm()
           << "), so no equilibrium exists: constrain the mechanism";
        throw SolverError(os.str());
      }
      use_pinv = true;
      res.singular = true;
    }
  }

  std::unique_ptr<LinearSolve> lin;
  if (use_pinv) {
    lin = std::make_unique<LinearSolve>(LinearSolver::automatic, opt, true);
  } else {
    lin = std::make_unique<LinearSolve>(
        opt.linear == LinearSolver::external ? LinearSolver::umfpack : opt.linear, opt, false);
  }
  // Quasi-Newton on the symmetric part of an unsymmetric tangent (see LinearSolver::symmetrized).
  bool quasi = !use_pinv &&
               (opt.linear == LinearSolver::symmetrized || opt.linear == LinearSolver::external ||
                (opt.linear == LinearSolver::automatic && !model.symmetric_tangent() &&
                 rs.num_free() >= opt.symmetrized_min_dofs));
  std::unique_ptr<LinearSolve> qlin;
  if (quasi)
    qlin = std::make_unique<LinearSolve>(
        opt.linear == LinearSolver::external ? LinearSolver::external : LinearSolver::symmetrized,
        opt, false);
  bool have_qfactor = false, refactored = false, used_exact = false;
  std::shared_ptr<RowMajorMatrix> rows;  // reduced tangent rows of the quasi-Newton iterations
  bool external_reads_rows = false;      // opt.external was factored from `rows` (shared)
  // The full tangent of the quasi-Newton iterations, refilled in place by tangent_into (one
  // allocation); freed after each extraction above kKeptTangentNonzeros (1e6 bricks: 3 GB).
  SparseMatrix tangent_buffer;
  double kmax = 0;  // largest |K_ij| of the last assembled tangent (round-off floor)
  const auto abs_max = [](const SparseMatrix& K) {
    double m = 0;
    for (Eigen::Index k = 0; k < K.nonZeros(); ++k) m = std::max(m, std::abs(K.valuePtr()[k]));
    return m;
  };
  const auto count_factor = [&] { ++res.factorizations; };
  const int steps = opt.load_steps;
  double lambda_prev = 0;
  for (int s = 1; s <= steps; ++s) {
    const double lambda = static_cast<double>(s) / steps;
    model.set_load_scale(lambda);
    const Eigen::VectorXd f = lambda * f_ext;
    std::vector<double> hist;
    int it = 0, stagnant = 0;
    double r_first = -1;
    double eta = opt.gmres_forcing_start;  // Eisenstat-Walker forcing term of the last solve
    // The watched point of a non-monotone first step (see the line search).
    struct Watch {
      Eigen::VectorXd x, dx;
      double rn, rt;
    };
    std::optional<Watch> watch;
    int newton_steps = 0;  // line searches done in this load step
    // Predictor with the prescribed-displacement increment: K_ff dx_f = r_f - K_fD du_D.
    const Eigen::VectorXd dD = (lambda - lambda_prev) * uD;
    if (dD.size() > 0 && dD.cwiseAbs().maxCoeff() > 0) {
      const SparseMatrix K = model.tangent(x);
      kmax = abs_max(K);
      Eigen::VectorXd b = rs.gather(model.forces(x) + f) - rs.extract_fd(K) * dD;
      Eigen::VectorXd dx;
      if (quasi) {
        qlin->factor(symmetric_part(rs.extract_ff(K)), where(s, steps, it));
        have_qfactor = true;
        external_reads_rows = false;
        dx = qlin->solve(b, where(s, steps, it));
      } else {
        lin->factor(rs.extract_ff(K), where(s, steps, it));
        used_exact = true;
        dx = lin->solve(b, where(s, steps, it));
      }
      count_factor();
      x += rs.scatter(dx);
      for (size_t i = 0; i < fixed.size(); ++i) x(fixed[i]) += dD(static_cast<Eigen::Index>(i));
      ++it;
    }
    for (;; ++it) {
      Eigen::VectorXd R;
      try {
        R = model.forces(x) + f;
      } catch (const SolverError& e) {
        throw SolverError("solve_static: " + where(s, steps, it) + ": " + e.what());
      }
      const Eigen::VectorXd r = rs.gather(R);
      double rn = r.norm();
      if (!std::isfinite(rn)) {
        throw SolverError("solve_static: " + where(s, steps, it) +
                          ": the residual is NaN or Inf (diverged)");
      }
      const double ref = f.norm() + rs.gather_fixed(R).norm();
      hist.push_back(rn);
      if (r_first < 0) r_first = std::max(rn, ref);
      if (rn <= opt.rtol * ref + opt.atol) break;
      if (rn > opt.divergence_factor * std::max(r_first, 1e-300)) {
        throw SolverError("solve_static: " + where(s, steps, it) + ": diverged (residual " +
                          std::to_string(rn) + " N grew above " +
                          std::to_string(opt.divergence_factor) + " times its initial value)");
      }
      const int max_it = opt.max_iterations * (quasi || (have_qfactor && !used_exact) ? 4 : 1);
      if (it >= max_it) {
        std::ostringstream os;
        os << "solve_static: load step " << s << "/" << steps << ": no convergence in " << max_it
           << " iterations (residual " << rn << " N, tolerance " << opt.rtol * ref + opt.atol
           << " N); try more load steps";
        throw SolverError(os.str());
      }
      Eigen::VectorXd dx;
      const bool ext = opt.linear == LinearSolver::external;
      if (quasi) {
        // Inexact Newton: GMRES on the exact reduced tangent, preconditioned by the CHOLMOD
        // factor of its symmetric part (or the caller's solver on it; flexible GMRES keeps the
        // preconditioned vectors), refactored when GMRES needs many iterations.
        // The reduced tangent's rows are kept across iterations and overwritten in place (its
        // pattern is fixed); an external solver reads their symmetric part through the shared
        // pointer instead of a copy. At most two matrices of the free DOFs coexist besides the
        // preconditioner (the tangent and these rows): at 1e6 bricks each is 3 GB.
        if (!rows) rows = std::make_shared<RowMajorMatrix>();
        bool pattern_kept;
        {
          model.tangent_into(x, tangent_buffer);
          kmax = abs_max(tangent_buffer);
          pattern_kept = rs.extract_ff_rows_into(tangent_buffer, *rows);
          // swap, not assignment: Eigen 3.4 copy-assigns an empty matrix and keeps the buffer.
          if (tangent_buffer.nonZeros() > kKeptTangentNonzeros) SparseMatrix().swap(tangent_buffer);
        }
        const RowMajorMatrix& Ar = *rows;
        try {
          if (!have_qfactor || refactored || (external_reads_rows && !pattern_kept)) {
            if (ext) {
              opt.external->factor_symmetric_part(rows);
              external_reads_rows = true;
            } else {
              qlin->factor(symmetric_part(Ar), where(s, steps, it));
            }
            have_qfactor = true;
            count_factor();
          }
          refactored = false;
          const std::string w = where(s, steps, it);
          Eigen::VectorXd dxf;
          // A fixed preconditioner (a factor, a V-cycle) needs no stored preconditioned
          // vectors; an inner iterative solve does (flexible GMRES).
          const bool flexible = ext && !opt.external->is_linear();
          double gmres_tol = 1e-8;
          if (opt.gmres_forcing_start > 0) {
            if (hist.size() >= 2) {  // choice 2, with its safeguard
              const double ratio = rn / hist[hist.size() - 2];
              const double prev = eta;
              eta = 0.9 * ratio * ratio;
              if (0.9 * prev * prev > 0.1) eta = std::max(eta, 0.9 * prev * prev);
            }
            eta = std::min(eta, 0.1);
            // No tighter than what reaches the tolerance (half of it), nor than 1e-8.
            gmres_tol = std::max({eta, 0.5 * (opt.rtol * ref + opt.atol) / rn, 1e-8});
          }
          const int gi = gmres(
              Ar, r,
              [&](const Eigen::VectorXd& v) {
                if (!ext) return qlin->solve(v, w);
                Eigen::VectorXd z = opt.external->solve(v);
                res.linear_iterations += opt.external->last_iterations();
                return z;
              },
              gmres_tol, opt.gmres_max_iterations, opt.gmres_restart, flexible, dxf);
          if (gi < 0) throw SolverError("GMRES did not converge");
          res.linear_iterations += gi;
          refactored = gi > opt.gmres_refactor_iterations;
          dx = rs.scatter(dxf);
        } catch (const SolverError&) {
          quasi = false;  // e.g. an indefinite symmetric part: exact tangent below
        }
      }
      if (!quasi) {
        const SparseMatrix K = model.tangent(x);
        kmax = abs_max(K);
        lin->factor(rs.extract_ff(K), where(s, steps, it));
        used_exact = true;
        count_factor();
        dx = rs.scatter(lin->solve(r, where(s, steps, it)));
      }
      if (!dx.allFinite()) {
        throw SolverError("solve_static: " + where(s, steps, it) +
                          ": the Newton step is NaN or Inf (singular tangent)");
      }
      // Backtracking line search on |r| with a watchdog (Chamberlain, Powell, Lemarechal and
      // Pedersen, Math. Prog. Study 16, 1982; Nocedal and Wright, section 15.6). The first full
      // step of a load step is taken even if it fails the decrease test, when |r| grows at most
      // watchdog_growth times: under a small load the quadratic (geometric) spring terms make
      // the step from rest raise |r| although it lands next to the equilibrium. The next full
      // step must then bring |r| below the watched point's; otherwise the iteration returns
      // there and backtracks along the watched direction (one tangent and solve lost).
      double alpha = 1, best = std::numeric_limits<double>::infinity(), best_alpha = 0;
      std::string why;
      bool ok = false;
      {
        const double rt = safe_norm(model, rs, x + dx, f, &why);
        const double r_ref = watch ? watch->rn : rn;
        if (rt <= (1 - 1e-4) * r_ref) {
          ok = true;
          watch.reset();
        } else if (watch) {
          x = watch->x;  // back to the watched point, backtracking along its direction
          dx = watch->dx;
          rn = watch->rn;
          best = watch->rt;
          best_alpha = 1;
          watch.reset();
        } else if (opt.watchdog_growth > 1 && newton_steps == 0 && std::isfinite(rt) &&
                   rt <= opt.watchdog_growth * rn) {
          watch = Watch{x, dx, rn, rt};
          ok = true;
        } else if (rt < best) {
          best = rt;
          best_alpha = 1;
        }
      }
      if (!ok)
        for (int k = 1; k <= opt.line_search_max; ++k) {
          alpha *= 0.5;
          const double rt = safe_norm(model, rs, x + alpha * dx, f, &why);
          if (rt < best) {
            best = rt;
            best_alpha = alpha;
          }
          if (rt <= (1 - 1e-4 * alpha) * rn) {
            ok = true;
            break;
          }
        }
      if (!ok) {
        // At the round-off floor of the force evaluation (k (l - L0) cancels to ~eps k |x|),
        // no decrease is possible: accept as converged.
        const double floor = 1e3 * std::numeric_limits<double>::epsilon() * kmax *
                             std::max(1.0, x.cwiseAbs().maxCoeff()) *
                             std::sqrt(1.0 * rs.num_free());
        if (rn <= floor) {
          res.converged_at_roundoff = true;
          break;
        }
        if (quasi) {
          // The symmetric approximation gave no descent: exact tangent from here on.
          quasi = false;
          continue;
        }
        if (!std::isfinite(best)) {
          throw SolverError("solve_static: " + where(s, steps, it) +
                            ": every line-search trial step failed (" + why + "): diverged");
        }
        if (++stagnant > opt.max_stagnant) {
          throw SolverError("solve_static: " + where(s, steps, it) +
                            ": stagnated (the line search found no decrease of the residual " +
                            std::to_string(rn) + " N in " + std::to_string(stagnant) +
                            " consecutive iterations)");
        }
        alpha = best_alpha;
      } else {
        stagnant = 0;
      }
      x += alpha * dx;
      ++newton_steps;
    }
    res.iterations.push_back(it);
    res.residuals.push_back(std::move(hist));
    lambda_prev = lambda;
  }
  const std::string qname = opt.linear == LinearSolver::external && opt.external
                                ? opt.external->name()
                                : (qlin ? qlin->name() : "");
  if (have_qfactor && !used_exact) {
    res.linear_solver = qname + "-symmetrized";
  } else if (have_qfactor) {
    res.linear_solver = qname + "-symmetrized+" + lin->name();
  } else {
    res.linear_solver = lin->name();
  }
  res.x = x;
  res.displacements = unflatten(x - model.rest_positions());
  Eigen::VectorXd R = model.forces(x) + f_ext;
  res.reactions = Eigen::VectorXd::Zero(n);
  for (int d : fixed) res.reactions(d) = R(d);
  return res;
}

StaticResult solve_static(const mesh::Problem& problem, const ModelOptions& mopt,
                          const StaticOptions& opt) {
  mesh::validate(problem);
  auto model = make_model(problem.mesh, problem.material, mopt);
  const Eigen::MatrixX3d loads = mesh::consistent_nodal_loads(problem);
  if (mopt.kind == ModelKind::baudet && mopt.rule == CorrectiveRule::applied) {
    // `applied`: F_i of each brick is the external load on its +i face corners (exact for the
    // single-brick tensile test, the paper's convention).
    CorrectiveSet* cs = model->corrective_mutable();
    for (int b = 0; b < problem.mesh.num_bricks(); ++b)
      for (int i = 0; i < 3; ++i) {
        double F = 0;
        for (int a = 0; a < 8; ++a)
          if ((a >> i) & 1) F += loads(problem.mesh.bricks(b, a), i);
        cs->applied(b, i) = F;
      }
  }
  return solve_static(*model, flatten(loads), mesh::dirichlet_dofs(problem), opt);
}

}  // namespace mssfem::mss
