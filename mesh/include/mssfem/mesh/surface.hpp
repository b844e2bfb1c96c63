#pragma once
// Closed (or nearly closed) triangle surfaces voxelized into bricks.
#include <Eigen/Core>
#include <string>

#include "mssfem/mesh/geometry.hpp"

namespace mssfem::mesh {

/// A triangle surface.
struct TriangleSurface {
  Eigen::MatrixX3d vertices;  ///< #V by 3 positions, metres
  Eigen::MatrixX3i triangles; ///< #T by 3 vertex indices
};

/// Reads OFF, STL (ASCII or binary), OBJ or PLY by extension; polygons are fan-triangulated.
/// Throws InputError naming the file when it cannot be read, is empty or has non-finite values.
TriangleSurface read_surface(const std::string& path);

/// Writes ASCII STL (used by tests and examples).
void write_stl(const std::string& path, const TriangleSurface& s);

/// What the voxelizer found about the surface.
struct SurfaceReport {
  int boundary_edges = 0;      ///< edges used by one triangle (holes)
  int nonmanifold_edges = 0;   ///< edges used by more than two triangles
  int components = 0;          ///< connected components of triangles
  double enclosed_volume = 0;  ///< |signed volume| by the divergence theorem, m^3
};
SurfaceReport analyse(const TriangleSurface& s);

/// Generalized winding number of the surface at p (1 inside a closed surface, 0 outside;
/// fractional and robust near holes). Jacobson et al. 2013.
double winding_number(const TriangleSurface& s, const Eigen::Vector3d& p);

/// Voxelizes: a brick of size h is on when the winding number at its centre is >= 0.5. The grid
/// covers the surface's bounding box. Throws InputError if no brick is inside (the surface
/// encloses nothing, or h is larger than the shape).
VoxelGrid voxelize(const TriangleSurface& s, const Eigen::Vector3d& h,
                   SurfaceReport* report = nullptr);

}  // namespace mssfem::mesh
