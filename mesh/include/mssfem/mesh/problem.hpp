#pragma once
// One description of an elastic problem on a brick mesh: material, named boundary sets and
// loads. Both the MSS (mss/) and the deal.II reference (fem_reference/) consume it, so they see
// the same mesh, the same sets and the same discrete loads.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/material.hpp"  // Material, validate(Material)

namespace mssfem::mesh {

/// A named boundary set: boundary faces (for tractions, and deal.II boundary ids) and the nodes
/// they touch; a node-only set (faces empty) may carry Dirichlet conditions and point loads.
struct BoundarySet {
  std::vector<BrickFace> faces;  ///< boundary faces, sorted
  std::vector<int> nodes;        ///< node indices, sorted, unique
};

/// The set of the given faces: faces sorted (duplicates removed) and the nodes they touch.
BoundarySet face_set(const HexMesh& mesh, std::vector<BrickFace> faces);
/// Boundary faces whose centroid lies on the plane x[axis] = value (within tol * brick size).
BoundarySet faces_on_plane(const HexMesh& mesh, int axis, double value, double tol = 1e-9);
/// Boundary faces whose rest centroid satisfies the predicate.
BoundarySet faces_where(const HexMesh& mesh,
                        const std::function<bool(const Eigen::Vector3d&)>& centroid_predicate);
/// Nodes whose rest position satisfies the predicate (no faces).
BoundarySet nodes_where(const HexMesh& mesh,
                        const std::function<bool(const Eigen::Vector3d&)>& position_predicate);

/// A vector field of the rest position: metres in; metres, Pa or N/m^3 out (verification
/// problems: manufactured solutions, linear tractions, imposed homogeneous strains).
using Field = std::function<Eigen::Vector3d(const Eigen::Vector3d&)>;

/// Prescribed displacement on the nodes of a set, on the selected components.
struct Dirichlet {
  std::string set;
  std::array<bool, 3> components = {{true, true, true}};
  Eigen::Vector3d value = Eigen::Vector3d::Zero();  ///< metres
  Field field = {};  ///< when set: the displacement at each node's rest position (replaces value)
};

/// Traction (force per rest area) on the faces of a set: uniform, or a field.
struct SurfaceTraction {
  std::string set;
  Eigen::Vector3d traction = Eigen::Vector3d::Zero();  ///< Pa
  Field field = {};  ///< when set: the traction at each rest point, Pa (replaces traction)
};

/// Force on each node of a set.
struct PointLoad {
  std::string set;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();  ///< N, applied to every node of the set
};

/// The full description: mesh, material, named sets and loads.
struct Problem {
  HexMesh mesh;
  Material material;
  std::map<std::string, BoundarySet> sets;
  std::vector<Dirichlet> dirichlet;
  std::vector<SurfaceTraction> tractions;
  std::vector<PointLoad> point_loads;
  std::optional<Eigen::Vector3d> gravity;  ///< m/s^2; body force rho * g when set
  Field body_force = {};  ///< N/m^3 at each rest point, added to rho g when set

  const BoundarySet& set(const std::string& name) const;  ///< throws InputError if unknown
};

/// An order of magnitude of the strains the loads cause, independent of the model.
struct LoadScale {
  double force = 0;         ///< sum over the nodes of |consistent nodal load|, N
  double displacement = 0;  ///< largest prescribed displacement component, m
  double length = 0;        ///< largest extent of the mesh's bounding box, m
  double strain = 0;        ///< max(force / (E length^2), displacement / length)
};
LoadScale load_scale(const Problem& p);

/// The smallest load strain scale accepted. Below it, the displacements fall under the
/// resolution of positions in double precision (measured: the shear beam's mean error moves by
/// 6e-4 of itself at a scale of 2e-15 and reads a zero solution at 2e-16; docs/reliability.md),
/// so the problem is refused, not solved.
inline constexpr double kMinLoadStrain = 1e-13;

/// Checks the material, that every referenced set exists and is not empty, that tractions act
/// on face sets, that gravity comes with rho > 0, and that non-zero loads have a strain scale of
/// at least kMinLoadStrain. Throws InputError naming the item.
void validate(const Problem& p);

/// Total rest area of a set's faces, m^2.
double set_area(const HexMesh& mesh, const BoundarySet& s);

/// Traction (Pa) whose resultant over the set's faces is the given force (N).
Eigen::Vector3d traction_for_resultant(const Problem& p, const std::string& set,
                                       const Eigen::Vector3d& resultant);

/// #N by 3 Q1-consistent nodal loads, N: a uniform traction t puts t int_face N_a dA on each face
/// corner (1/4 of the face's force on a box), gravity rho g int_brick N_a dV on each brick corner
/// (rho g V/8 on a box); point loads add as given. Traction and body-force fields: int N_a t dA
/// and int N_a b dV by 2x2 and 2x2x2 Gauss (as the deal.II reference's Q1 assembly).
Eigen::MatrixX3d consistent_nodal_loads(const Problem& p);

/// Dirichlet values per degree of freedom 3*node + component, sorted by dof (a field condition
/// evaluated at the node's rest position); a later condition on the same dof overrides an
/// earlier one.
std::map<int, double> dirichlet_dofs(const Problem& p);

}  // namespace mssfem::mesh
