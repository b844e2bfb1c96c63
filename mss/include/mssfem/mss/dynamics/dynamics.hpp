#pragma once
// The paper's simulation loop (section 5.2): forces -> accelerations -> integration, with
// symplectic Euler, velocity Verlet, implicit Euler or Newmark average acceleration (Newton per
// step), optional Rayleigh damping C = alpha M + beta K0 (K0 the reduced rest tangent), a
// Gershgorin stable-step estimate and damped (kinetic) dynamic relaxation to equilibrium.
#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss {

/// newmark: average acceleration (trapezoidal rule, beta = 1/4, gamma = 1/2), implicit with
/// Newton per step like implicit_euler, unconditionally stable and free of numerical damping.
enum class Integrator { symplectic_euler, velocity_verlet, implicit_euler, newmark };
Integrator parse_integrator(const std::string& name);

struct DynamicsState {
  int step = 0;
  double time = 0;
  const Eigen::VectorXd* x = nullptr;  ///< positions, flat 3N
  const Eigen::VectorXd* v = nullptr;  ///< velocities, flat 3N
  double kinetic = 0;                  ///< 1/2 v^T M v, J
  double spring_energy = 0;            ///< W(x), J
  double total_energy = 0;             ///< kinetic + W - f_ext . (x - X), J
};

struct DynamicsOptions {
  Integrator integrator = Integrator::velocity_verlet;
  double dt = 0;        ///< time step, s; 0: safety * stable_time_step (explicit schemes)
  double safety = 0.9;  ///< fraction of the stable step used when dt = 0
  int steps = 1000;
  double alpha = 0;  ///< mass-proportional damping, 1/s
  double beta = 0;   ///< stiffness-proportional damping, s
  bool allow_unstable =
      false;  ///< explicit dt above the stable one: refuse (InputError) unless set
  int newton_max_iterations = 25;  ///< implicit Euler
  /// Energy blow-up guard: stop (SolverError) when the total energy rises above its step-0
  /// value by more than this many times the energy scale max(|KE_0| + |W_0|, |f_ext| D), D the
  /// rest bounding-box diagonal (a stable run conserves or dissipates it). 0 disables.
  double max_energy_growth = 100;
  double newton_rtol = 1e-10;
  /// Implicit Euler: keep the factorization, across iterations and steps (modified Newton),
  /// while each iteration cuts the residual by at least this factor; refactor at the current
  /// iterate when one does not (0: full Newton, refactor every iteration). As simulate_driven.
  double reuse_factor_rate = 0.2;
  /// Implicit schemes: `automatic` solves with CHOLMOD or UMFPACK, and an unsymmetric tangent
  /// from 3000 free DOFs of a 3D brick lattice with GMRES preconditioned by the lattice
  /// multigrid's V-cycle of the Jacobian; `multigrid` always with the latter (InputError off a
  /// lattice); cholmod, umfpack as named. Any choice gives the same steps within the Newton
  /// tolerance.
  LinearSolver linear = LinearSolver::automatic;
  /// Called after every step (and once at step 0); return false to stop.
  std::function<bool(const DynamicsState&)> callback;
};

struct DynamicsResult {
  Eigen::VectorXd x, v;
  double dt = 0, stable_dt = 0, time = 0;
  int steps = 0;
  std::vector<double> total_energy;  ///< per step, starting with step 0
  bool unstable_dt = false;          ///< dt above stable_dt (only with allow_unstable)
  int newton_iterations = 0;         ///< implicit Euler, summed over the steps
  int factorizations = 0;            ///< implicit Euler: numeric factorizations (or hierarchies)
  long long linear_iterations = 0;   ///< implicit Euler with the multigrid: GMRES iterations
  std::string linear_solver;         ///< "explicit", "cholmod", "umfpack", "lattice-mg-gmres"
};

/// 2 / omega_max (damped: (2/omega)(sqrt(1 + xi^2) - xi)) with omega_max^2 bounded by
/// Gershgorin on M^{-1} K at rest over the free DOFs. Throws InputError if a free DOF has no mass.
double stable_time_step(const ForceModel& model, const std::vector<int>& fixed_dofs,
                        double alpha = 0, double beta = 0);

/// Integrates M a = forces(x) + f_ext - C v from (x0, v0) (rest and zero if null), Dirichlet DOFs
/// held at X + u_D. Throws InputError for a bad dt and SolverError on NaN/Inf, energy blow-up
/// (max_energy_growth) or Newton failure.
DynamicsResult simulate(ForceModel& model, const Eigen::VectorXd& f_ext,
                        const std::map<int, double>& dirichlet, const DynamicsOptions& opt,
                        const Eigen::VectorXd* x0 = nullptr, const Eigen::VectorXd* v0 = nullptr);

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
