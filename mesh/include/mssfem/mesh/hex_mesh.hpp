#pragma once
// The brick assembly that both the MSS and the FEM reference consume (paper section 1: "the
// geometrical model as an assembly of elementary hexahedral bricks").
#include <Eigen/Core>
#include <array>
#include <vector>

namespace mssfem::mesh {

/// #B by 8 brick corner indices; corner a = sx + 2 sy + 4 sz (model.md section 1).
using BrickCorners = Eigen::Matrix<int, Eigen::Dynamic, 8, Eigen::RowMajor>;

/// A hexahedral brick mesh, axis-aligned at rest, shared nodes merged.
struct HexMesh {
  Eigen::MatrixX3d nodes;   ///< #N by 3 rest positions, metres
  BrickCorners bricks;      ///< #B by 8 corner node indices, order a = sx + 2 sy + 4 sz
  Eigen::MatrixX3d sizes;   ///< #B by 3 rest sizes (Lx, Ly, Lz) per brick, metres
  Eigen::MatrixX3i ijk;     ///< #B by 3 grid cell indices of each brick (voxel meshes), or empty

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

/// Rest area of a brick face, square metres.
double face_area(const HexMesh& mesh, const BrickFace& f);

/// Rest centroid of a brick face, metres.
Eigen::Vector3d face_centroid(const HexMesh& mesh, const BrickFace& f);

/// Checks sizes > 0, finite coordinates, corner positions consistent with sizes (not inverted,
/// not degenerate) and no unused or duplicate nodes; throws InputError naming the brick.
void validate(const HexMesh& mesh);

}  // namespace mssfem::mesh
