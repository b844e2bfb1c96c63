#pragma once
// The 8-node trilinear brick at finite strain (total Lagrangian) with a hyperelastic law of
// materials/hyperelastic.hpp (St. Venant-Kirchhoff or compressible neo-Hookean), 2x2x2 Gauss
// quadrature, as a conservative mss::ForceModel.
//
// At each Gauss point q of brick e, with reference gradients g_a = dN_a/dX and weight
// w_q = det J (the 2-point rule has unit weights):
//   F = I + sum_a u_a (x) g_a  (= sum_a x_a (x) g_a; u = x - X, so F = I exactly at rest)
//   energy(x)          = sum_e sum_q W(F) w_q
//   energy_gradient(x) = sum_e sum_q P(F) g_a w_q           (node a, flat 3N)
//   energy_hessian(x)  : K_(3a+i)(3b+k) = sum_q sum_JL g_aJ A_iJkL g_bL w_q,  A = dP/dF
// forces = -energy_gradient, tangent = energy_hessian (exactly symmetric: each element matrix
// is symmetrized), on the node-block sparsity of LinearBrickModel. Corner order
// a = sx + 2 sy + 4 sz as in brick_fem.hpp. Both laws reduce to the linear Q1 brick
// (BrickFormulation::q1) at small strain; unlike it, the energy is invariant under rigid
// rotations.
#include <Eigen/Core>
#include <memory>
#include <vector>

#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::models {

class HyperelasticBrickModel final : public BrickElementModel {
 public:
  /// Throws InputError for a bad material (mesh::validate), an empty mesh, a bad corner index,
  /// or a brick with det J <= 0 or not finite at a Gauss point (inverted or degenerate; the
  /// message names the brick). Bricks may be distorted; masses are mss::lumped_masses.
  HyperelasticBrickModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                         materials::HyperelasticLaw law);

  /// neo_hookean: +inf when det F <= 0 at a Gauss point.
  double energy(const Eigen::VectorXd& x) const override;
  mss::SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  void tangent_into(const Eigen::VectorXd& x, mss::SparseMatrix& K) const override;
  /// neo_hookean: SolverError "... brick b inverted: det F = ... at a Gauss point" when
  /// det F <= 0 (also tangent, forces, energy_hessian). SVK is defined for every F.
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override;

  materials::HyperelasticLaw law() const { return law_; }
  const materials::Lame& lame() const { return lame_; }

 private:
  using Grad8 = Eigen::Matrix<double, 8, 3>;  ///< row a: dN_a/dX at one Gauss point
  using Corners = Eigen::Matrix<double, 8, 3>;
  void check(const Eigen::VectorXd& x) const;              ///< size
  Corners corners(const Eigen::VectorXd& v, int b) const;  ///< rows v_a of brick b's corners
  /// F = I + Grad u at Gauss point q of brick b from the corner displacements ue; with
  /// require_positive, neo_hookean: SolverError unless det F > 0.
  Eigen::Matrix3d deformation_gradient(const Corners& ue, int b, int q,
                                       bool require_positive) const;
  void assemble(const Eigen::VectorXd& x, double* values) const;

  materials::HyperelasticLaw law_;
  materials::Lame lame_;
  mesh::BrickCorners bricks_;
  std::vector<Grad8> grad_;     ///< 8 b + q: reference gradients dN_a/dX
  std::vector<double> weight_;  ///< 8 b + q: det J (unit Gauss weights)
  mss::SparseMatrix pattern_;   ///< the tangent's sparsity, values zero
  /// 64 b + 8 c + a: index in pattern_'s values of entry (3 a, 3 c) of brick b's element
  /// matrix (row 3 a + r, column 3 c + k at slot + k stride + r).
  std::vector<int> slot_;
  std::vector<int> stride_;  ///< 8 b + c: distance between the columns of corner c's node
};

/// Builds a HyperelasticBrickModel (InputError as its constructor).
std::unique_ptr<mss::ForceModel> make_hyperelastic_brick_model(const mesh::HexMesh& mesh,
                                                               const mesh::Material& material,
                                                               materials::HyperelasticLaw law);

}  // namespace mssfem::models
