#pragma once
// Many symplectic Euler steps with the state kept inside: the fast path of long explicit runs.
// When the nodes are points of a brick lattice (any `box_grid` of equal bricks, or a voxel mask
// of them: the lattice's other points are holes) x and v are held as structure of arrays, one
// array per axis, the stiffnesses blocked 8 nodes by direction, and the corrective forces of
// every rule evaluated across 8 bricks at once in the same pass, so the step reads only
// contiguous vector runs; any other model steps flat 3N state through
// MassSpringModel::symplectic_euler_step.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

struct LatticeSoA;  // mss/src/lattice/lattice_soa.hpp

class ExplicitStepper {
 public:
  /// x, v: initial state, flat 3N (m, m/s); minv per DOF, 1/kg (0 at fixed DOFs, which then keep
  /// x and v); f_ext per DOF, N. The model must outlive the stepper. Throws InputError when a
  /// size is not 3N, x, v or f_ext is not finite, or minv is negative or not finite. The lattice
  /// path copies the model's load scale (rule `applied`) here.
  ExplicitStepper(const MassSpringModel& model, const Eigen::VectorXd& x, const Eigen::VectorXd& v,
                  const Eigen::VectorXd& minv, const Eigen::VectorXd& f_ext);
  ~ExplicitStepper();
  ExplicitStepper(const ExplicitStepper&) = delete;
  ExplicitStepper& operator=(const ExplicitStepper&) = delete;

  /// `steps` steps of v += dt (minv (forces(x) + f_ext) - alpha v), x += dt v (alpha: the
  /// damping, 0 unless set). On a lattice each node's force is summed in a fixed order (bitwise
  /// independent of the thread count) that may differ from forces(x) in the last bits. Throws
  /// InputError for dt <= 0.
  void step(double dt, int steps = 1);
  /// One step as step(dt) that also returns, at the positions x before the step and from the
  /// same pass, the internal forces forces(x) at the listed DOFs (f(i) at dofs[i], N) and the
  /// spring energy W(x), J. Throws InputError for dt <= 0 or a DOF out of range.
  void step_reporting(double dt, const std::vector<int>& dofs, Eigen::VectorXd& f, double& W);

  /// Mass-proportional (Rayleigh alpha) damping, 1/s: a = minv (f + f_ext) - alpha v. Throws
  /// InputError unless alpha >= 0 and finite.
  void set_damping(double alpha);
  /// Replaces f_ext (flat 3N, N). Throws InputError for a wrong size or a non-finite entry.
  void set_external_forces(const Eigen::VectorXd& f_ext);
  /// Sets x and v of the listed DOFs (flat indices 3 node + axis) to x(i), v(i): a prescribed
  /// motion between steps (their minv is 0, so a step only moves them by dt v).
  void set_dofs(const std::vector<int>& dofs, const Eigen::VectorXd& x, const Eigen::VectorXd& v);
  Eigen::VectorXd positions() const;   ///< flat 3N, m
  Eigen::VectorXd velocities() const;  ///< flat 3N, m/s
  /// Both into x and v (resized to 3N; no allocation when they already have that size).
  void state(Eigen::VectorXd& x, Eigen::VectorXd& v) const;
  /// True when the state is held as structure of arrays (the lattice path, corrective forces
  /// included).
  bool structure_of_arrays() const { return soa_ != nullptr; }
  /// Bytes one step reads and writes (arrays touched once each): the lattice path's k per slot
  /// (8), x, v, minv, f_ext (144 per lattice point) and with bricks their flag (8 per point),
  /// else MassSpringModel::fused_step_bytes.
  double step_bytes() const;

 private:
  void gather(int first, Eigen::VectorXd& out) const;  // lattice: arrays first..first+2, 3N
  const MassSpringModel& model_;
  std::unique_ptr<LatticeSoA> soa_;
  Eigen::VectorXd buf_;                   // lattice: x, y, z, vx, vy, vz, minv (3), f_ext (3)
  Eigen::VectorXd x_, v_, minv_, f_ext_;  // otherwise: flat 3N
  double alpha_ = 0;
  Eigen::VectorXd force_, energy_;  // lattice: step_reporting's outputs (3 len, len)
  Eigen::VectorXd energy_blocks_;   // lattice: energy_ summed per kLatticeBlock points
  std::vector<int> report_dofs_;    // the DOFs force_chunks_ was built for
  std::vector<unsigned char> force_chunks_;
  void flat_step(double dt, Eigen::VectorXd* f, double* W);
  void lattice_step(double dt, bool report);
};

}  // namespace mssfem::mss
