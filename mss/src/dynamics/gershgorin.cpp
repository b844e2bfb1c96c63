// Gershgorin bounds on M^-1 K at rest: the stable explicit time step, and the fictitious masses
// of damped dynamic relaxation (paper section 5.2).
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/solvers/modes.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss {
namespace {

/// The Dirichlet map's DOFs (with the planar z DOFs, held at 0) and their values.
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
