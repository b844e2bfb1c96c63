#pragma once
// mss-mc, the mode-corrected spring brick (docs/models.md, section mss-mc): a spring brick (the
// springs-volume brick, or Baudet's) plus one corotational corrective force per brick that gives
// the brick, at small strain, exactly the stiffness of the incompatible-mode brick (fem-q1i):
//
//   K_c = K_q1i(L) - K_s(L)                       (24 x 24, once per brick shape L)
//   F   = sum_a x_a gbar_a^T,  gbar_a = (1/V0) int grad N_a dV = (s_x/4Lx, s_y/4Ly, s_z/4Lz)
//   F   = R S                  (polar decomposition; F is Baudet's mean gradient [g_i / L_i])
//   y_a = R^T (x_a - xbar) - (X_a - Xbar),   f_c = -R K_c y   (R acting on each corner's 3-vector)
//
// K_s is the spring brick's own rest tangent (springs, the volume energy or Baudet's corrective
// forces). Both K_q1i and K_s are exact for rigid motions, so K_c annihilates them and f_c = 0
// under any rigid motion (objectivity); the linearisation of f_c at rest is -K_c u, so the model's
// rest tangent is K_q1i brick by brick. K_c does NOT annihilate homogeneous shear: the springs
// carry a uniform shear stress to the corners along the diagonals, not as the element's
// consistent nodal forces (|K_c e_shear| = 0.094 |K_c| |e_shear| on a cube over springs-volume).
//
// Tangent (exact, rotation's variation included): with dR = R [w]x, G = tr(S) I - S and
// w = G^-1 sum_b gbar_b x (R^T dx_b) (Omega dx, 3 x 24),
//   K = -df/dx = R K_c R^T - R (H - K_c Z) Omega,   H rows a: [h_a]x (h = K_c y), Z rows b:
//   [z_b]x (z_b = R^T (x_b - xbar)).
// f_c is not the gradient of 1/2 y^T K_c y (the difference is second order in y), so the model
// follows the convention of Baudet's corrective forces: energy, energy_gradient and
// energy_hessian are the spring brick's conservative part only; forces and tangent include f_c.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::models {

/// The spring brick the correction is added to.
enum class McBase { springs_volume, baudet };
inline constexpr Choice<McBase> kMcBaseChoices[] = {
    {McBase::springs_volume, "springs-volume", "the springs-volume brick"},
    {McBase::baudet, "baudet", "Baudet's brick, with its corrective rule"}};
inline constexpr Choices<McBase> kMcBases{"mss-mc base", kMcBaseChoices};

struct ModeCorrectedOptions {
  McBase base = McBase::springs_volume;
  /// Baudet base only: its corrective rule and negative-stiffness policy (model.md section 4-5).
  mss::CorrectiveRule rule = mss::CorrectiveRule::deformation;
  mss::NegativeStiffness negative_stiffness = mss::NegativeStiffness::reject;
};

using McMatrix = Eigen::Matrix<double, 24, 24>;  ///< DOF 3 a + r, corner a = sx + 2 sy + 4 sz
using McVector = Eigen::Matrix<double, 24, 1>;
using McCorners = Eigen::Matrix<double, 8, 3>;  ///< row a: corner a

/// The spring brick's rest tangent K_s of a box brick of sizes L (m), N/m.
McMatrix spring_brick_rest_tangent(const Eigen::Vector3d& L, const mesh::Material& material,
                                   const ModeCorrectedOptions& options);
/// K_c = K_q1i(L) - K_s(L), N/m. Throws InputError for a bad material or sizes.
McMatrix mode_correction_stiffness(const Eigen::Vector3d& L, const mesh::Material& material,
                                   const ModeCorrectedOptions& options);

/// Rotation R of the polar decomposition F = R S (S symmetric positive definite), by Higham's
/// scaled Newton iteration. Returns false if det F <= 0 or is not finite (inverted brick).
bool polar_rotation(const Eigen::Matrix3d& F, Eigen::Matrix3d& R, Eigen::Matrix3d& S);

/// The corrective force f_c of one brick (24, N) at corners x, its rest shape the box of sizes L
/// (m), and when K is given its tangent -df_c/dx (exact). Returns false for an inverted brick.
bool mode_correction_forces(const McCorners& x, const Eigen::Vector3d& L, const McMatrix& Kc,
                            McVector& f, McMatrix* K = nullptr);

/// The mss-mc model of a box-brick mesh. forces = spring brick + sum_b f_c; tangent includes
/// the correction (unsymmetric away from rest); masses are the spring brick's (rho V0 / 8).
/// forces / tangent throw SolverError naming the first brick whose mean gradient is inverted.
/// Deterministic for any thread count (each node sums its bricks' shares in one order).
class ModeCorrectedModel final : public mss::ForceModel {
 public:
  /// Throws InputError for bad material, a brick that is not an axis-aligned box of its sizes
  /// (naming it), or a spring brick that refuses the sizes (springs-volume's aspect limit).
  ModeCorrectedModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                     const ModeCorrectedOptions& options = {});
  ~ModeCorrectedModel() override;

  int num_nodes() const override { return base_->num_nodes(); }
  const Eigen::VectorXd& rest_positions() const override { return base_->rest_positions(); }
  const Eigen::VectorXd& masses() const override { return base_->masses(); }
  double energy(const Eigen::VectorXd& x) const override { return base_->energy(x); }
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override;
  mss::SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override {
    return base_->energy_gradient(x);
  }
  mss::SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override {
    return base_->energy_hessian(x);
  }
  bool symmetric_tangent() const override { return false; }
  void set_load_scale(double s) override { base_->set_load_scale(s); }

  const mss::ForceModel& base() const { return *base_; }
  /// Corrective forces only (flat 3N, N).
  Eigen::VectorXd correction_forces(const Eigen::VectorXd& x) const;
  /// Distinct brick shapes, i.e. K_c matrices computed (one on a lattice).
  int num_shapes() const { return static_cast<int>(Kc_.size()); }

 private:
  McCorners corners(const Eigen::VectorXd& x, int b) const;
  void check_size(const Eigen::VectorXd& x) const;

  std::unique_ptr<mss::ForceModel> base_;
  mesh::BrickCorners bricks_;
  Eigen::MatrixX3d sizes_;
  std::vector<int> shape_;  ///< per brick: index into Kc_
  std::vector<McMatrix, Eigen::aligned_allocator<McMatrix>> Kc_;
  // Bricks by colour (CSR): bricks of one colour share no node, so each colour's forces are
  // added in parallel without conflicts, and each node sums its bricks' shares in colour order
  // for any thread count. Greedy colouring in brick order (8 colours on a lattice).
  std::vector<int> colour_ptr_, colour_bricks_;
};

std::unique_ptr<mss::ForceModel> make_mode_corrected_model(const mesh::HexMesh& mesh,
                                                           const mesh::Material& material,
                                                           const ModeCorrectedOptions& options);

}  // namespace mssfem::models
