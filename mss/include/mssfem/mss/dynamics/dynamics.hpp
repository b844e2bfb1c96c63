#pragma once
// The paper's simulation loop (section 5.2): forces -> accelerations -> integration of
//   M a = f(x) + f_ext(t) - C v,   C = alpha M + beta K0 (Rayleigh, K0 the reduced rest tangent),
// lumped masses M, from rest or a given state, with a set of driven DOFs held at rest or moved
// along a path u_D(t) (fixed and dragged nodes) and a constant or time-dependent load. One entry
// point, `simulate`, with symplectic Euler, velocity Verlet, implicit Euler or Newmark average
// acceleration (Newton per step); a Gershgorin stable-step estimate; and damped (kinetic) dynamic
// relaxation to equilibrium.
//
// Energy bookkeeping: total = kinetic + W(x) - f_ext(t) . (x - X); drive_work is the work done by
// the reactions at the driven DOFs and dissipated the damping work, so for an exact integrator
// total - total(0) = drive_work + work of f_ext changes - dissipated.
#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss {

/// newmark: average acceleration (trapezoidal rule, beta = 1/4, gamma = 1/2), implicit with
/// Newton per step like implicit_euler, unconditionally stable and free of numerical damping.
enum class Integrator { symplectic_euler, velocity_verlet, implicit_euler, newmark };
inline constexpr Choice<Integrator> kIntegratorChoices[] = {
    {Integrator::symplectic_euler, "symplectic_euler",
     "explicit, first order: v += dt a(x, v), then x += dt v"},
    {Integrator::velocity_verlet, "velocity_verlet", "explicit, second order, symplectic"},
    {Integrator::velocity_verlet, "explicit", "velocity_verlet"},
    {Integrator::implicit_euler, "implicit_euler",
     "implicit, first order, numerically damped (Newton per step)"},
    {Integrator::newmark, "newmark",
     "implicit average acceleration, no numerical damping (Newton per step); held DOFs only"}};
/// The time integrators of `simulate`.
inline constexpr Choices<Integrator> kIntegrators{"integrator", kIntegratorChoices};

/// The driven DOFs (flat index 3 node + component, sorted, unique) and their displacement from
/// rest: held at `values` (one entry per DOF; empty: 0) unless `displacement` is given, then
/// moved along u_D(t) (one entry per DOF, same order). The z DOFs of planar models are held at
/// rest besides.
struct PrescribedMotion {
  std::vector<int> dofs;
  Eigen::VectorXd values;
  std::function<Eigen::VectorXd(double t)> displacement;
};

/// The external load, N per DOF (flat 3N): `constant` (empty: none) unless `of_time` gives
/// f_ext(t).
struct ExternalLoad {
  Eigen::VectorXd constant;
  std::function<Eigen::VectorXd(double t)> of_time;
};

/// What is set in motion: the driven DOFs, the load and the state at t = 0 (x0: positions, m;
/// v0: velocities, m/s; flat 3N; empty: rest and zero; the driven DOFs start at X + u_D(0) with
/// zero velocity).
struct DynamicsProblem {
  PrescribedMotion prescribed;
  ExternalLoad load;
  Eigen::VectorXd x0, v0;
  /// A Dirichlet map (DOF -> displacement, m) held, a constant load f_ext (N, flat 3N), from
  /// rest.
  static DynamicsProblem held(const std::map<int, double>& dirichlet, Eigen::VectorXd f_ext);
};

/// The state after a step (and at step 0), as the callback sees it.
struct DynamicsState {
  int step = 0;
  double time = 0;
  const Eigen::VectorXd* x = nullptr;  ///< positions, flat 3N
  const Eigen::VectorXd* v = nullptr;  ///< velocities, flat 3N
  double kinetic = 0;                  ///< 1/2 v^T M v, J
  double spring_energy = 0;            ///< W(x), J
  double total_energy = 0;             ///< kinetic + W - f_ext(t) . (x - X), J
  double drive_work = 0;               ///< cumulated work of the driven DOFs' reactions, J
  double dissipated = 0;               ///< cumulated damping work, J
  int newton_iterations = 0;           ///< this step (implicit schemes)
};

struct DynamicsOptions {
  Integrator integrator = Integrator::velocity_verlet;
  double dt = 0;        ///< time step, s; 0: safety * stable_time_step (explicit schemes)
  double safety = 0.9;  ///< fraction of the stable step used when dt = 0
  /// Explicit dt above the stable one: refuse (InputError) unless set.
  bool allow_unstable = false;
  int steps = 1000;
  double alpha = 0;  ///< mass-proportional damping, 1/s
  double beta = 0;   ///< stiffness-proportional damping, s
  /// Energy blow-up guard for held DOFs and a constant load: stop (SolverError) when the total
  /// energy rises above its step-0 value by more than this many times the energy scale
  /// max(|KE_0| + |W_0|, |f_ext| D), D the rest bounding-box diagonal (a stable run conserves
  /// or dissipates it). 0 disables; no guard with a moving drive or a time-dependent load.
  double max_energy_growth = 100;
  /// Implicit schemes: Newton stops when |r_free| <= newton_rtol (|inertia| + |f_int| +
  /// |f_ext|), tested after each of at most newton_max_iterations updates (and before the first).
  int newton_max_iterations = 30;
  double newton_rtol = 1e-10;
  /// Also stop at |r_free| <= 64 eps k_max D sqrt(free DOFs) (k_max the largest diagonal entry
  /// of K0): forces at the round-off of the largest stiffness, whatever newton_rtol.
  bool newton_roundoff_floor = false;
  /// Implicit schemes: keep the factorization, across iterations and steps (modified Newton),
  /// while each iteration cuts the residual by at least this factor; refactor at the current
  /// iterate when one does not (0: full Newton, refactor every iteration).
  double reuse_factor_rate = 0.2;
  /// Implicit schemes: `automatic` solves with CHOLMOD or UMFPACK, and an unsymmetric tangent
  /// from 3000 free DOFs of a 3D brick lattice with GMRES preconditioned by the lattice
  /// multigrid's V-cycle of the Jacobian; `multigrid` always with the latter (InputError off a
  /// lattice); cholmod, umfpack as named. Any choice gives the same steps within the Newton
  /// tolerance.
  LinearSolver linear = LinearSolver::automatic;
  /// Explicit schemes with beta = 0 on a brick lattice (ExplicitStepper): every step after the
  /// first in one structure-of-arrays pass over springs and bricks (the same steps to
  /// round-off). false: forces() and flat updates.
  bool lattice_stepper = false;
  /// Called after every step (and once at step 0); return false to stop.
  std::function<bool(const DynamicsState&)> callback;
};

struct DynamicsResult {
  Eigen::VectorXd x, v;  ///< the last state reported, flat 3N
  double dt = 0, stable_dt = 0, time = 0;
  int steps = 0;
  std::vector<double> total_energy;       ///< per step, starting with step 0
  bool unstable_dt = false;               ///< dt above stable_dt (only with allow_unstable)
  double drive_work = 0, dissipated = 0;  ///< J, as DynamicsState at the last step
  long long newton_iterations = 0;        ///< implicit schemes, summed over the steps
  long long factorizations = 0;     ///< implicit schemes: numeric factorizations (or hierarchies)
  long long linear_iterations = 0;  ///< implicit schemes with the multigrid: GMRES iterations
  std::string linear_solver;        ///< "explicit", "cholmod", "umfpack", "lattice-mg-gmres"
  bool lattice_stepper = false;     ///< the explicit steps went through ExplicitStepper's pass
};

/// 2 / omega_max (damped: (2/omega)(sqrt(1 + xi^2) - xi)) with omega_max^2 bounded by
/// Gershgorin on M^{-1} K at rest over the free DOFs. Throws InputError if a free DOF has no mass.
double stable_time_step(const ForceModel& model, const std::vector<int>& fixed_dofs,
                        double alpha = 0, double beta = 0);

/// Integrates M a = forces(x) + f_ext(t) - C v from the problem's initial state, the driven DOFs
/// at X + u_D(t). Throws InputError for bad options, DOFs, sizes or dt, and SolverError on
/// NaN/Inf, energy blow-up (max_energy_growth) or Newton failure (naming the step and time).
DynamicsResult simulate(ForceModel& model, const DynamicsProblem& problem,
                        const DynamicsOptions& opt);

struct RelaxationOptions {
  double rtol = 1e-10;  ///< |r| <= rtol (|f_ext| + |reactions|)
  int max_steps = 2000000;
  double safety = 0.9;  ///< fictitious masses m_i = sum_j |K_ij| / (safety ... ), dt = 1
};
struct RelaxationResult {
  Eigen::VectorXd x;
  Eigen::MatrixX3d displacements;
  int steps = 0;
  double residual = 0;
};

/// Damped dynamic relaxation to equilibrium: fictitious Gershgorin masses (dt = 1), kinetic
/// damping (velocities zeroed at each kinetic-energy peak). Throws SolverError if not converged.
RelaxationResult dynamic_relaxation(ForceModel& model, const Eigen::VectorXd& f_ext,
                                    const std::map<int, double>& dirichlet,
                                    const RelaxationOptions& opt = {});

}  // namespace mssfem::mss
