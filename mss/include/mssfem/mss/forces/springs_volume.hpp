#pragma once
// springs-volume: a conservative, exactly isotropic brick mass-spring system (docs/models.md,
// section springs-volume). Per brick: 12 edge springs, 12 face-diagonal springs (2 per face),
// 4 body-diagonal springs and the volume energy W_v = kappa_v V0 (J - 1)^2 / 2 of the exact
// trilinear volume V = J V0 of the 8 current corners. The stiffnesses solve the six small-strain
// isotropy equations C(springs) + kappa_v delta_ij delta_kl = C(lambda, mu) in closed form:
//   kappa_v = lambda - mu,  tau = 4 k_body / (D^2 V0)  (the free parameter),
//   4 k_f,k L_i^2 L_j^2 / (d_ij^2 V0) = mu - tau L_i^2 L_j^2   (face normal to k, diagonal d_ij),
//   4 k_i L_i^2 / V0 = mu (3 - L_i^2 / L_j^2 - L_i^2 / L_k^2) + tau L_i^4   (edges along i).
// With u_i = 1/L_i^2 and t = tau / mu, every stiffness is >= 0 iff t_lo <= t <= t_hi,
//   t_lo = max(0, max_i u_i (u_j + u_k - 3 u_i)),  t_hi = min_{i<j} u_i u_j,
// an interval that is non-empty iff L_max / L_min <= sqrt(3). The member used is
// t = t_lo + f (t_hi - t_lo) with f = tau_fraction (default 1/4): t_lo itself (f = 0, no body
// springs in a cube) leaves zero-energy mechanisms (e.g. 1 x 1 x s bricks with s = sqrt(1.5)
// or s <= 1/sqrt(2)); f = 1/4 keeps every spring > 0 strictly inside the limit and is
// within 5 % of the f maximising the softest non-rigid brick mode (docs/models_springs_volume.md).
#include <Eigen/Core>
#include <memory>
#include <mutex>
#include <vector>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {

/// Largest admissible L_max / L_min of a springs-volume brick: sqrt(3).
inline constexpr double kSpringsVolumeMaxAspect = 1.7320508075688772;
/// Default position f of tau in its admissible interval [t_lo, t_hi] (header comment).
inline constexpr double kSpringsVolumeTauFraction = 0.25;

/// Per-brick constants of the springs-volume model (before merging shared springs).
struct VolumeBrickStiffness {
  Eigen::Vector3d k_edge = Eigen::Vector3d::Zero();  ///< each of the 4 edges along axis i, N/m
  /// Each of the 4 diagonals of the 2 faces normal to axis i, N/m.
  Eigen::Vector3d k_face = Eigen::Vector3d::Zero();
  double k_body = 0;   ///< each of the 4 body diagonals, N/m
  double kappa_v = 0;  ///< volume modulus lambda - mu, Pa (negative for nu < 1/4)
};

/// Closed-form stiffnesses of a brick of rest sizes L (m), tau at fraction tau_fraction in [0, 1]
/// of its admissible interval. Validates E, nu (validate_elastic), L (finite, > 0) and the
/// fraction; throws InputError naming the sizes and the limit sqrt(3) when L_max / L_min >
/// sqrt(3) (no tau keeps every stiffness >= 0).
VolumeBrickStiffness springs_volume_stiffness(const Eigen::Vector3d& L, double E, double nu,
                                              double tau_fraction = kSpringsVolumeTauFraction);

/// The springs of every brick (12 edges, 12 face diagonals, 4 body diagonals, always all 28, so
/// that each brick couples all its corner pairs even when k_body = 0), shared springs merged
/// with summed stiffness in order of first appearance (brick by brick). Throws InputError naming
/// the brick, its sizes and the limit for an inadmissible aspect ratio.
SpringSet springs_volume_springs(const mesh::HexMesh& mesh, double E, double nu,
                                 double tau_fraction = kSpringsVolumeTauFraction);

/// The 8 corners of a brick, row a = corner a = sx + 2 sy + 4 sz (mesh/trilinear.hpp), metres.
using BrickPositions = mesh::trilinear::Corners;
/// Flat corner-major vectors and matrices: entry 3 a + i is component i of corner a.
using BrickVector = mesh::trilinear::CornerVector;
using BrickMatrix = mesh::trilinear::CornerMatrix;

// The exact trilinear volume V and its derivatives dV/dx, d2V/dx2 are mesh::trilinear::volume,
// volume_and_gradient and volume_hessian.

/// W_v = kappa_v V0 (J - 1)^2 / 2, J = V / V0 (J, Pa * m^3).
double volume_energy(const BrickPositions& x, double V0, double kappa_v);
/// dW_v/dx = kappa_v (J - 1) dV/dx.
BrickVector volume_energy_gradient(const BrickPositions& x, double V0, double kappa_v);
/// d2W_v/dx2 = kappa_v / V0 dV/dx (dV/dx)^T + kappa_v (J - 1) d2V/dx2.
BrickMatrix volume_energy_hessian(const BrickPositions& x, double V0, double kappa_v);

/// The springs-volume model: a springs-only MassSpringModel plus sum_b W_v. Conservative:
/// energy = springs + sum W_v, forces = -dW/dx, tangent = energy_hessian = d2W/dx2 (symmetric,
/// the springs' sparsity), energy_gradient = -forces. Lumped masses rho V0 / 8 per corner.
/// energy / forces / tangent throw SolverError naming the first brick (by index) whose volume
/// ratio J is <= 0 or not finite (collapsed or inverted). Deterministic for any thread count.
class SpringsVolumeModel final : public ForceModel {
 public:
  /// Throws InputError for bad material (E, nu, rho), bricks or aspect ratios.
  SpringsVolumeModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                     double tau_fraction = kSpringsVolumeTauFraction);
  ~SpringsVolumeModel() override;

  int num_nodes() const override { return springs_->num_nodes(); }
  const Eigen::VectorXd& rest_positions() const override { return springs_->rest_positions(); }
  const Eigen::VectorXd& masses() const override { return springs_->masses(); }
  double energy(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override;
  SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  void tangent_into(const Eigen::VectorXd& x, SparseMatrix& K) const override;
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override { return -forces(x); }
  SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override { return tangent(x); }
  bool symmetric_tangent() const override { return true; }

  /// The springs-only part (no corrective).
  const MassSpringModel& spring_model() const { return *springs_; }
  double kappa_v() const { return kappa_v_; }
  int num_bricks() const { return static_cast<int>(bricks_.rows()); }
  /// Volume ratio J = V / V0 of every brick at x (no check).
  Eigen::VectorXd volume_ratios(const Eigen::VectorXd& x) const;

 private:
  BrickPositions corners(const Eigen::VectorXd& x, int b) const;
  /// J of brick b at x; throws SolverError naming the brick if J <= 0 or not finite.
  double checked_ratio(const Eigen::VectorXd& x, int b) const;
  /// J of brick b at x (as checked_ratio), its corners X and dV/dx into dV.
  double ratio_and_gradient(const Eigen::VectorXd& x, int b, BrickPositions& X,
                            BrickVector& dV) const;
  void check_size(const Eigen::VectorXd& x) const;

  std::unique_ptr<MassSpringModel> springs_;
  mesh::BrickCorners bricks_;
  Eigen::VectorXd V0_;
  double kappa_v_ = 0;
  std::unique_ptr<ScatterSchedule> schedule_;  // bricks in groups scattering to disjoint nodes
  // Rank of corner a's node among the nodes coupled to corner c's node in the springs' tangent
  // pattern (entry 64 e + 8 a + c of brick e), found once from the first assembled tangent.
  mutable std::once_flag pos_once_;
  mutable std::vector<int> block_pos_;
};

/// The springs-volume model of a brick mesh with the default member (kSpringsVolumeTauFraction;
/// construct SpringsVolumeModel for another). Throws InputError for bad input.
std::unique_ptr<ForceModel> make_springs_volume_model(const mesh::HexMesh& mesh,
                                                      const mesh::Material& material);

}  // namespace mssfem::mss
