#pragma once
// Dynamics with time-dependent Dirichlet values: a set of prescribed DOFs moved along a
// path u_D(t) (dragged nodes; fixed nodes are u_D = 0) and a time-dependent external load, with
// Rayleigh damping C = alpha M + beta K0 (K0 the rest tangent). Implicit Euler (Newton per step,
// factorization reused while it converges fast) or the explicit schemes of dynamics.hpp.
//
// Energy bookkeeping: total = kinetic + W(x) - f_ext(t) . (x - X); drive_work is the work done by
// the reactions at the prescribed DOFs and dissipated the damping work, so for an exact
// integrator total - total(0) = drive_work + work of f_ext changes - dissipated.
#include <Eigen/Core>
#include <functional>
#include <vector>

#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss {

/// Prescribed DOFs (flat index 3 node + component, sorted, unique) and their displacement from
/// rest at time t (one entry per DOF, same order). An empty function means u_D = 0.
struct PrescribedMotion {
  std::vector<int> dofs;
  std::function<Eigen::VectorXd(double t)> displacement;
};

struct DrivenState {
  int step = 0;
  double time = 0;
  const Eigen::VectorXd* x = nullptr;  ///< positions, flat 3N
  const Eigen::VectorXd* v = nullptr;  ///< velocities, flat 3N
  double kinetic = 0;                  ///< 1/2 v^T M v, J
  double spring_energy = 0;            ///< W(x), J
  double total_energy = 0;             ///< kinetic + W - f_ext(t) . (x - X), J
  double drive_work = 0;               ///< cumulated work of the prescribed-DOF reactions, J
  double dissipated = 0;               ///< cumulated damping work, J
  int newton_iterations = 0;           ///< this step (implicit Euler)
};

struct DrivenOptions {
  Integrator integrator = Integrator::implicit_euler;
  double dt = 0;  ///< s; 0: safety * stable step (explicit schemes only)
  double safety = 0.9;
  int steps = 100;
  double alpha = 0;  ///< mass-proportional damping, 1/s
  double beta = 0;   ///< stiffness-proportional damping, s
  bool allow_unstable = false;
  int newton_max_iterations = 30;
  double newton_rtol = 1e-8;  ///< |r_free| <= rtol (|inertia| + |f_int| + |f_ext|)
  /// Implicit Euler: keep the factorization while each iteration cuts the residual by at least
  /// this factor (0: full Newton, refactor every iteration).
  double reuse_factor_rate = 0.2;
  /// As DynamicsOptions::linear (the lattice multigrid from 3000 free DOFs of a 3D lattice).
  LinearSolver linear = LinearSolver::automatic;
  /// Explicit schemes with beta = 0 on a brick lattice (ExplicitStepper): every step after the
  /// first in one structure-of-arrays pass over springs and bricks. false: forces() and flat
  /// updates (the same steps to round-off).
  bool lattice_stepper = true;
  /// Called after every step (and at step 0); return false to stop.
  std::function<bool(const DrivenState&)> callback;
};

struct DrivenResult {
  Eigen::VectorXd x, v;
  double dt = 0, stable_dt = 0, time = 0;
  int steps = 0;
  std::vector<double> total_energy;  ///< per step, from step 0
  double drive_work = 0, dissipated = 0;
  long long newton_iterations = 0, factorizations = 0;
  long long linear_iterations = 0;  ///< implicit schemes with the multigrid: GMRES iterations
  std::string linear_solver;
  bool lattice_stepper = false;  ///< the explicit steps went through ExplicitStepper's pass
};

/// Integrates M a = forces(x) + f_ext(t) - C v from rest, the prescribed DOFs at X + u_D(t).
/// f_ext may be empty (no load). Throws InputError for bad options or DOFs, SolverError on
/// NaN/Inf or Newton failure (naming the step and time).
DrivenResult simulate_driven(ForceModel& model, const PrescribedMotion& motion,
                             const std::function<Eigen::VectorXd(double t)>& f_ext,
                             const DrivenOptions& opt);

}  // namespace mssfem::mss
