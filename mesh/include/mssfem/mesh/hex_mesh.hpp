#pragma once
// The brick assembly that both the MSS and the FEM reference consume (paper section 1: "the
// geometrical model as an assembly of elementary hexahedral bricks").
#include <Eigen/Core>
#include <array>
#include <functional>
#include <string>
#include <vector>

namespace mssfem::mesh {

/// #B by 8 brick corner indices; corner a = sx + 2 sy + 4 sz (model.md section 1).
using BrickCorners = Eigen::Matrix<int, Eigen::Dynamic, 8, Eigen::RowMajor>;

/// Vertex k of a VTK_HEXAHEDRON or a Gmsh hexahedron (element type 5) -- bottom face 0-3
/// counter-clockwise seen from the top, top face 4-7 above them -- is corner kVtkHexCorner[k]
/// (a = sx + 2 sy + 4 sz). The permutation is its own inverse.
inline constexpr std::array<int, 8> kVtkHexCorner = {0, 1, 3, 2, 4, 5, 7, 6};

/// A hexahedral brick mesh, shared nodes merged. Each brick is the trilinear image of the unit
/// cube: x(s) = sum_a N_a(s) x_a, N_a the trilinear shape functions, s in [0,1]^3 (their
/// formulas, Gauss rules and volumes: trilinear.hpp). A *box mesh*
/// has every brick an axis-aligned box at rest (voxel grids); a general mesh (mapped blocks,
/// distorted patches) has `sizes` empty. Models built on box bricks only (the Baudet brick,
/// model.md section 3) refuse a general mesh with an error naming the first non-box brick.
struct HexMesh {
  Eigen::MatrixX3d nodes;   ///< #N by 3 rest positions, metres
  BrickCorners bricks;      ///< #B by 8 corner node indices, order a = sx + 2 sy + 4 sz
  /// #B by 3 rest sizes (Lx, Ly, Lz) per brick, metres, when every brick is an axis-aligned
  /// box; 0 by 3 for a general mesh.
  Eigen::MatrixX3d sizes;
  Eigen::MatrixX3i ijk;     ///< #B by 3 grid cell indices of each brick (grid meshes), or empty

  int num_nodes() const { return static_cast<int>(nodes.rows()); }
  int num_bricks() const { return static_cast<int>(bricks.rows()); }
};

/// A face of a brick: face = 2 * axis + side, side 0 the face at s_axis = 0, 1 at s_axis = 1.
struct BrickFace {
  int brick = 0;
  int face = 0;
  int axis() const { return face / 2; }
  int side() const { return face % 2; }
  friend bool operator==(const BrickFace&, const BrickFace&) = default;
  friend auto operator<=>(const BrickFace&, const BrickFace&) = default;
};

/// Local corner indices (0..7) of a brick face, counter-clockwise seen from outside.
std::array<int, 4> face_corners(int face);

/// All faces that belong to exactly one brick (the mesh boundary), sorted by (brick, face).
std::vector<BrickFace> boundary_faces(const HexMesh& mesh);

/// True when the mesh carries box sizes (every brick an axis-aligned box; see HexMesh).
bool is_box_mesh(const HexMesh& mesh);

/// The first brick that is not an axis-aligned box at rest (corner a at corner 0 plus
/// s * (corner 7 - corner 0) within 1e-9 of its size, all sizes > 0), or -1 if none.
int first_non_box_brick(const HexMesh& mesh);

/// Sets mesh.sizes to the box sizes when every brick is an axis-aligned box, else empties it.
void assign_box_sizes(HexMesh& mesh);

/// Throws InputError "<who> takes axis-aligned box bricks only; brick b ... is not one" unless
/// is_box_mesh(mesh). `who` names the model.
void require_box_mesh(const HexMesh& mesh, const std::string& who);

/// Rest corners of brick b, one row per corner a, metres.
Eigen::Matrix<double, 8, 3> brick_nodes(const HexMesh& mesh, int b);

/// Rest volume of brick b, cubic metres: the box's product of sizes, or (a general brick) the
/// sum of its load weights (trilinear::load_weights; exact for the trilinear map, equal to
/// trilinear::volume up to round-off).
double brick_volume(const HexMesh& mesh, int b);

/// int_brick N_a dV for the 8 corners, cubic metres (V / 8 each on a box, else
/// trilinear::load_weights): the Q1-consistent share of a uniform body force.
Eigen::Matrix<double, 8, 1> brick_load_weights(const HexMesh& mesh, int b);

/// int_brick N_a b(x) dV for the 8 corners (one row each), N, of a body-force field b (N/m^3)
/// of the rest position (trilinear::field_loads).
Eigen::Matrix<double, 8, 3> brick_field_loads(
    const HexMesh& mesh, int b, const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& field);

/// Rest area of a brick face, square metres (the box's product of sizes, else the sum of
/// trilinear::face_load_weights; exact when planar).
double face_area(const HexMesh& mesh, const BrickFace& f);

/// int_face N_a dA for the face's 4 corners in face_corners() order, square metres (area / 4
/// each on a box, else trilinear::face_load_weights): the Q1-consistent share of a uniform
/// traction.
Eigen::Vector4d face_load_weights(const HexMesh& mesh, const BrickFace& f);

/// Rest centroid of a brick face, metres.
Eigen::Vector3d face_centroid(const HexMesh& mesh, const BrickFace& f);

/// int_face N_a t(x) dA for the face's 4 corners (face_corners order, one row each), N, of a
/// traction field t (Pa) of the rest position (trilinear::face_field_loads).
Eigen::Matrix<double, 4, 3> face_field_loads(
    const HexMesh& mesh, const BrickFace& f,
    const std::function<Eigen::Vector3d(const Eigen::Vector3d&)>& field);

/// Why the trilinear brick with corners X (one row per corner a = sx + 2 sy + 4 sz, metres) is
/// not admissible: "has det J = ... <= 0 at corner q (corner 0 at (...)): the brick is inverted
/// or degenerate, ..." when det J <= 1e-12 h^3 (h its largest corner distance) at one of the 8
/// corners or the centre; empty when it is admissible.
std::string trilinear_defect(const Eigen::Matrix<double, 8, 3>& X);

/// Checks finite coordinates, valid corner indices and (every_node_used) no unused nodes; on a
/// box mesh, sizes > 0 and corner positions consistent with the sizes; on a general mesh,
/// det J > 0 at the 8 corners and the centre of every brick (not inverted, not degenerate,
/// corners in the order a = sx + 2 sy + 4 sz). Throws InputError naming the brick.
/// every_node_used = false checks a subset of a mesh's bricks over all of its nodes.
void validate(const HexMesh& mesh, bool every_node_used = true);

}  // namespace mssfem::mesh
