#pragma once
// Internal to mss: the explicit integrators' common step (symplectic_euler.cpp,
// velocity_verlet.cpp). Both kick, drift and kick on the free DOFs:
//   vh = v + k1 dt a(x, v),  x1 = x + dt vh,  a1 = a(x1, vh),  v1 = vh + k2 dt a1,
// velocity Verlet with k1 = k2 = 1/2, symplectic Euler with k1 = 1, k2 = 0; the driven DOFs
// are put at X + u_D(t1) and move with velocity (x1 - x) / dt. On a brick lattice (model.md
// section 5.2's fast path) every step after the first is one ExplicitStepper pass
// (explicit_lattice.cpp).
#include <Eigen/Core>
#include <memory>

#include "dynamics/time_integrator.hpp"
#include "mssfem/mss/lattice/explicit_stepper.hpp"

namespace mssfem::mss::detail {

class ExplicitScheme : public TimeIntegrator {
 public:
  /// The state at step 0 and its acceleration; the lattice pass when DynamicsOptions
  /// lattice_stepper is set, beta = 0, steps >= 2 and the model is a MassSpringModel on a brick
  /// lattice.
  ExplicitScheme(MovingBody& body, const DynamicsOptions& opt);

  void step(int n, double t1) override;
  double spring_energy() const override;
  IntegratorReport report() const override;

 protected:
  /// vh = v + k1 dt a: the velocity that moves x over the step.
  virtual Eigen::VectorXd drift_velocity(const Eigen::VectorXd& v, const Eigen::VectorXd& a,
                                         double dt) const = 0;
  /// v1 = vh + k2 dt a1: the velocity at the step's end.
  virtual Eigen::VectorXd end_velocity(const Eigen::VectorXd& vh, const Eigen::VectorXd& a1,
                                       double dt) const = 0;
  /// v_n from the lattice pass's velocities before and after x_n (w = vh of step n, wn = vh of
  /// step n + 1 = w + dt a_n): as end_velocity(w, a_n, dt).
  virtual Eigen::VectorXd mid_velocity(const Eigen::VectorXd& w,
                                       const Eigen::VectorXd& wn) const = 0;

 private:
  /// The state of the lattice pass (explicit_lattice.cpp).
  struct Lattice {
    std::unique_ptr<ExplicitStepper> stepper;
    Eigen::VectorXd w, wn;         // the stepper's velocity at x_n, x_{n+1}: vh of steps n, n + 1
    Eigen::VectorXd xn, xf, wf;    // x_{n+1}; the fixed DOFs' positions and velocities there
    Eigen::VectorXd x_prev;        // x_{n-1}
    Eigen::VectorXd fint, f_set;   // forces at the driven DOFs; the load the stepper holds
    Eigen::VectorXd F_pre, F_cur;  // total force at the driven DOFs, steps n - 1 and n
    double W = 0;                  // W(x_n) from the pass
    bool W_from_pass = false;      // the state's W is W (else the model's energy)
  };
  void flat_step(double t1);
  void lattice_setup(const DynamicsOptions& opt);  // lattice_ when the fast path applies
  void lattice_begin();
  void lattice_pass(int k);   // x_k -> x_{k+1}; for k >= 2 also completes step k's state
  void lattice_after(int k);  // the pass's dissipation, then x_{k+1} becomes the state
  void lattice_final();       // the last step's state from one more force evaluation
  void lattice_drive_work();

  Eigen::VectorXd a_, F_, vh_;  // a and the total force at the state; the last drift velocity
  int steps_ = 0;
  std::unique_ptr<Lattice> lattice_;
};

}  // namespace mssfem::mss::detail
