#pragma once
// Internal to mss: what every time integrator of `simulate` shares (dynamics.hpp) - the body's
// lumped masses, Rayleigh damping C = alpha M + beta K0 (K0 the rest tangent), the driven DOFs
// held or moved along u_D(t), the load f_ext(t) and the time step, all checked once.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss::detail {

/// "step n (t = ... s)": where an error happened.
std::string step_at(int step, double t);

class MovingBody {
 public:
  /// Checks the options and the problem (InputError naming the input) and resolves the time
  /// step: opt.dt, or opt.safety times the stable step for an explicit scheme (which refuses a
  /// dt above the stable step unless opt.allow_unstable). Assembles K0 = tangent(X). The model
  /// must outlive the body.
  MovingBody(ForceModel& model, const DynamicsProblem& problem, const DynamicsOptions& opt,
             bool explicit_scheme);

  ForceModel& model() const { return model_; }
  const ReducedSystem& reduced() const { return rs_; }
  const Eigen::VectorXd& rest() const { return model_.rest_positions(); }
  /// Lumped masses per DOF (flat 3N, kg), their inverse on the free DOFs (0 on the fixed ones)
  /// and the free DOFs' masses.
  const Eigen::VectorXd& M() const { return M_; }
  const Eigen::VectorXd& Minv() const { return Minv_; }
  const Eigen::VectorXd& M_free() const { return M_free_; }
  double dt() const { return dt_; }
  double stable_dt() const { return stable_dt_; }
  /// An explicit scheme's dt above the stable step (allowed by DynamicsOptions::allow_unstable).
  bool unstable_dt() const { return unstable_; }
  double alpha() const { return alpha_; }
  double beta() const { return beta_; }
  const SparseMatrix& rest_tangent() const { return K0_; }
  bool damped() const { return alpha_ > 0 || beta_ > 0; }
  /// Rayleigh damping force C v = alpha M v + beta K0 v.
  Eigen::VectorXd damping(const Eigen::VectorXd& v) const;
  /// a = M^-1 (f(x) + f_ext - C v) on the free DOFs, 0 on the fixed ones; *F (if given) gets
  /// the total force f(x) + f_ext - C v.
  Eigen::VectorXd accel(const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                        const Eigen::VectorXd& f_ext, Eigen::VectorXd* F = nullptr) const;

  /// The driven DOFs (sorted), the planar z DOFs held besides, and both (the fixed DOFs).
  const std::vector<int>& driven() const { return driven_; }
  const std::vector<int>& held() const { return held_; }
  const std::vector<int>& fixed() const { return rs_.fixed_dofs(); }
  /// True when the driven DOFs move along u_D(t) (else they are held).
  bool moving() const { return static_cast<bool>(motion_.displacement); }
  /// The driven DOFs of x at X + u_D(t), the held ones at X.
  void impose(Eigen::VectorXd& x, double t) const;
  /// sum over the driven DOFs of R(d) dx(d): the work of the reactions R over a step dx.
  double reaction_work(const Eigen::VectorXd& R, const Eigen::VectorXd& dx) const;
  /// The state at t = 0: x0 (or X) and v0 (or 0), the fixed DOFs imposed with zero velocity.
  Eigen::VectorXd initial_positions() const;
  Eigen::VectorXd initial_velocities() const;

  /// True when f_ext depends on time.
  bool load_varies() const { return static_cast<bool>(load_.of_time); }
  /// f_ext at the current step (t = 0 until advance_load).
  const Eigen::VectorXd& load() const { return *f_; }
  /// f_ext(t1), kept until advance_load makes it the current step's (a constant load: itself).
  /// Throws InputError for a wrong size or a non-finite entry.
  const Eigen::VectorXd& load_at(double t1);
  void advance_load();

  /// The largest residual that is round-off of the forces: 64 eps k_max D sqrt(free DOFs).
  double roundoff_floor() const;

 private:
  Eigen::VectorXd displacement(double t) const;
  ForceModel& model_;
  PrescribedMotion motion_;
  ExternalLoad load_;
  Eigen::VectorXd x0_, v0_;
  std::vector<int> driven_, held_;
  ReducedSystem rs_;
  Eigen::VectorXd M_, Minv_, M_free_;
  double dt_ = 0, stable_dt_ = 0, alpha_ = 0, beta_ = 0;
  bool unstable_ = false;
  SparseMatrix K0_;
  Eigen::VectorXd f_now_, f_next_;  // a time-dependent load at the current and the next step
  const Eigen::VectorXd* f_ = nullptr;
};

}  // namespace mssfem::mss::detail
