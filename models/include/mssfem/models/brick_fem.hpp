#pragma once
// Element-local 8-node brick finite elements in Eigen (no deal.II): small-strain isotropic
// linear elasticity on general (possibly distorted) trilinear hexahedra, 2x2x2 Gauss quadrature.
//
//  - q1:      the standard trilinear (Q1) displacement element.
//  - q1i:     Wilson's incompatible modes (bubbles 1 - xi_k^2 per displacement component, 9
//             internal DOFs) with Taylor's correction (Taylor, Beresford & Wilson, IJNME 10,
//             1976): the bubble gradients use the centre Jacobian J0 and the weight
//             det J0 / det J, so their element integral vanishes and the patch test holds on
//             distorted bricks; the internal DOFs are statically condensed. Abaqus/CalculiX C3D8I.
//  - q1_bbar: Hughes' B-bar / mean dilatation (Hughes, IJNME 15, 1980): the volumetric part of
//             B uses the element-averaged shape-function gradients.
//
// Corner a = sx + 2 sy + 4 sz (reference coordinate xi = 2 sx - 1, ...; shape functions,
// gradients and the 2x2x2 rule on [-1,1]^3 of mesh/trilinear.hpp), DOF 3 a + r. Voigt
// order (xx, yy, zz, xy, yz, zx), engineering shear strains. Linear: no geometric stiffness, so
// the models are small-strain only (rigid rotations produce spurious strain).
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::models {

enum class BrickFormulation { q1, q1i, q1_bbar };

using BrickNodes = mesh::trilinear::Corners;        ///< corner positions, one row per corner
using BrickMatrix = Eigen::Matrix<double, 24, 24>;  ///< element stiffness, DOF 3 a + r

/// Element stiffness K_e = int B^T D B dV (q1i: condensed, K = Kuu - Kua Kaa^-1 Kau) of the
/// brick with corners X, N/m, D from mesh::Material{E, nu}. Not symmetrized: symmetric up to
/// round-off. Throws InputError for E and nu outside mesh::validate_elastic's ranges, or det J
/// <= 0 or not finite at a Gauss point (or, q1i, at the centre): an inverted or degenerate
/// brick.
BrickMatrix brick_stiffness(const BrickNodes& X, double E, double nu, BrickFormulation f);

/// What the brick finite-element models share (LinearBrickModel, HyperelasticBrickModel): the
/// rest positions, the lumped masses (mss::lumped_masses), forces = -energy_gradient, and a
/// symmetric tangent equal to energy_hessian.
class BrickElementModel : public mss::ForceModel {
 public:
  int num_nodes() const override { return static_cast<int>(masses_.size()); }
  const Eigen::VectorXd& rest_positions() const override { return rest_; }
  const Eigen::VectorXd& masses() const override { return masses_; }
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override { return -energy_gradient(x); }
  mss::SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override { return tangent(x); }
  bool symmetric_tangent() const override { return true; }

 protected:
  /// Checks the material (mesh::validate) and the mesh: nodes and bricks present, finite
  /// coordinates, corner indices in range (InputError "<who>: ...", naming the brick); sets the
  /// rest positions and the lumped masses. The bricks may be distorted.
  BrickElementModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                    const std::string& who);

  Eigen::VectorXd rest_;    ///< flat 3N rest positions, m
  Eigen::VectorXd masses_;  ///< #N lumped masses, kg
};

/// Linear FEM as a mss::ForceModel: the global stiffness K (symmetric, DOF 3 n + r) assembled
/// once. forces(x) = -K (x - X), energy(x) = 1/2 u^T K u, tangent = energy_hessian = K,
/// energy_gradient = K u (u = x - X, X the rest positions). Masses: mss::lumped_masses.
/// Bricks whose corners relative to corner 0 agree to 1e-12 of the brick size share one
/// element matrix (one per shape on a lattice).
class LinearBrickModel final : public BrickElementModel {
 public:
  /// Throws InputError for bad material or a bad brick (the message names the brick index).
  /// The mesh's bricks may be distorted (mesh::validate is not required to pass); mesh.sizes
  /// is used only for the lumped masses.
  LinearBrickModel(const mesh::HexMesh& mesh, const mesh::Material& material, BrickFormulation f);

  double energy(const Eigen::VectorXd& x) const override;
  mss::SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  void tangent_into(const Eigen::VectorXd& x, mss::SparseMatrix& K) const override;
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override;

  BrickFormulation formulation() const { return formulation_; }
  /// The assembled global stiffness K, N/m (column-major, exactly symmetric).
  const mss::SparseMatrix& stiffness() const { return K_; }
  /// Element matrices actually computed (distinct shapes, up to the cache's capacity).
  int element_evaluations() const { return element_evaluations_; }

 private:
  Eigen::VectorXd displacement(const Eigen::VectorXd& x) const;  ///< x - X, size checked

  BrickFormulation formulation_;
  mss::SparseMatrix K_;
  int element_evaluations_ = 0;
};

/// The Q1 consistent mass matrix, 3N by 3N, kg: M_(3a+r)(3b+r) = int rho N_a N_b dV (2x2x2
/// Gauss, exact). Each row sums to the brick-corner share int rho N_a dV of the lumped mass.
/// Throws InputError for rho <= 0 or an inverted brick.
mss::SparseMatrix q1_consistent_mass(const mesh::HexMesh& mesh, double rho);

/// Builds a LinearBrickModel (InputError as its constructor: the material by mesh::validate).
std::unique_ptr<mss::ForceModel> make_brick_fem_model(const mesh::HexMesh& mesh,
                                                      const mesh::Material& material,
                                                      BrickFormulation f);

}  // namespace mssfem::models
