#pragma once
// Internal to mss: the interface every time integrator of `simulate` implements, and the table
// that names them. Each integrator is one file of this folder (symplectic_euler.cpp,
// velocity_verlet.cpp, implicit_euler.cpp, newmark.cpp) and one row of kIntegratorTable
// (integrators.cpp, with the declaration of its factory); its keyword is in kIntegrators
// (dynamics.hpp).
#include <Eigen/Core>
#include <memory>
#include <string>

#include "dynamics/moving_body.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::mss::detail {

/// What an integrator did, summed over the steps.
struct IntegratorReport {
  long long newton_iterations = 0;
  long long factorizations = 0;     ///< numeric factorizations (multigrid: hierarchies built)
  long long linear_iterations = 0;  ///< GMRES iterations (multigrid)
  std::string linear_solver = "explicit";
  bool lattice_stepper = false;  ///< steps went through ExplicitStepper's pass
};

/// An integrator of M a = f(x) + f_ext(t) - C v over the steps of a MovingBody: built at the
/// body's initial state (step 0), then step(n, n dt) for n = 1, 2, ... in turn. After each call
/// x, v, the spring energy and the drive work and dissipation describe step n.
class TimeIntegrator {
 public:
  explicit TimeIntegrator(MovingBody& body)
      : body_(body), x_(body.initial_positions()), v_(body.initial_velocities()) {}
  virtual ~TimeIntegrator() = default;
  TimeIntegrator(const TimeIntegrator&) = delete;
  TimeIntegrator& operator=(const TimeIntegrator&) = delete;

  /// From step n - 1 to step n, t1 = n dt. Throws SolverError on a failed step.
  virtual void step(int n, double t1) = 0;

  const Eigen::VectorXd& x() const { return x_; }  ///< positions, flat 3N, m
  const Eigen::VectorXd& v() const { return v_; }  ///< velocities, flat 3N, m/s
  /// W(x), J (the model's energy at x unless the integrator has it from its step).
  virtual double spring_energy() const { return body_.model().energy(x_); }
  double drive_work() const { return drive_work_; }            ///< J, summed over the steps
  double dissipated() const { return dissipated_; }            ///< J, summed over the steps
  int step_newton_iterations() const { return step_newton_; }  ///< of the last step
  virtual IntegratorReport report() const { return {}; }

 protected:
  MovingBody& body_;
  Eigen::VectorXd x_, v_;
  double drive_work_ = 0, dissipated_ = 0;
  int step_newton_ = 0;
};

using MakeIntegrator = std::unique_ptr<TimeIntegrator> (*)(MovingBody& body,
                                                           const DynamicsOptions& opt);

/// One row of kIntegratorTable.
struct IntegratorKind {
  Integrator value;
  /// Conditionally stable: dt = 0 picks DynamicsOptions::safety times the stable step, and a
  /// larger dt than the stable one is refused unless allowed.
  bool explicit_scheme;
  MakeIntegrator make;
};
/// The row of an integrator (every Integrator has one).
const IntegratorKind& integrator_kind(Integrator value);

}  // namespace mssfem::mss::detail
