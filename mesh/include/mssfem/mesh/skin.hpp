#pragma once
// The "triangular skin" of a voxelized surface (paper section 6.4, Fig. 13): every vertex of the
// original triangle surface is bound to one brick and follows the trilinear interpolation of
// that brick's eight corners. A vertex inside a brick uses it; a vertex outside every brick (the
// voxelization is approximate) uses the nearest brick and is extrapolated trilinearly.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/surface.hpp"
#include "mssfem/mesh/vtk_io.hpp"

namespace mssfem::mesh {

/// Per surface vertex: its brick and its local coordinates s in the brick's rest box
/// (s in [0,1]^3 inside, outside for extrapolated vertices).
struct SkinBinding {
  std::vector<int> brick;  ///< brick index per vertex
  Eigen::MatrixX3d local;  ///< #V by 3 local coordinates
  int extrapolated = 0;    ///< vertices outside every brick (bound to the nearest one)
  double max_outside = 0;  ///< largest distance of such a vertex to its brick, metres
};

/// Binds the vertices (#V by 3, rest positions) to the bricks of `mesh`, built from `grid` by
/// build_hex_mesh (mesh.ijk gives each brick's cell). Throws InputError if the mesh is empty or
/// has no cell indices.
SkinBinding bind_skin(const HexMesh& mesh, const VoxelGrid& grid, const Eigen::MatrixX3d& vertices);

/// Skin vertex positions (#V by 3) for brick-node positions `nodes` (#N by 3):
/// x(s) = sum_a N_a(s) x_a of each vertex's brick at its local coordinates s (trilinear::point).
Eigen::MatrixX3d skin_positions(const HexMesh& mesh, const SkinBinding& binding,
                                const Eigen::MatrixX3d& nodes);

/// Writes the triangle surface at `positions` (#V by 3, or its own vertices if null) as VTK XML
/// PolyData (.vtp) with point fields (#V by 1 or 3), atomically.
void write_vtp(const std::string& path, const TriangleSurface& surface, const Fields& point_fields,
               const Eigen::MatrixX3d* positions = nullptr);

}  // namespace mssfem::mesh
