#pragma once
// Geometry descriptions turned into brick meshes. Every shape is a voxel mask on a regular grid
// of rectangular (not necessarily cubic) bricks; the mask is the single path to a HexMesh.
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "mssfem/mesh/hex_mesh.hpp"

namespace mssfem::mesh {

/// A regular grid of nx x ny x nz bricks of size h, with a mask of which bricks exist.
struct VoxelGrid {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  ///< min corner of cell (0,0,0), metres
  Eigen::Vector3d h = Eigen::Vector3d::Ones();       ///< brick size per axis, metres
  std::array<int, 3> n = {1, 1, 1};                  ///< bricks per axis
  std::vector<char> on;  ///< nx*ny*nz flags, index i + nx*(j + ny*k); 1 = brick present

  bool at(int i, int j, int k) const {
    return on[static_cast<size_t>(i + n[0] * (j + n[1] * k))] != 0;
  }
  int count() const;
};

/// Bricks per axis, e.g. parsed from "16x4x4".
using Resolution = std::array<int, 3>;
/// Parses "NXxNYxNZ" (or a single "N" for N x N x N); throws InputError naming the text.
Resolution parse_resolution(const std::string& text);

/// Axis-aligned box [lo, hi] split into res bricks.
VoxelGrid box_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Resolution& res);

/// Extruded L-shape: the footprint [x0,x1]x[y0,y1] minus the notch [xn,x1]x[yn,y1], extruded
/// over [z0,z1]; res counts bricks over the full bounding box (the notch must fall on brick
/// boundaries). Paper Fig. 11: [0,4]^2 minus [2,4]^2, z in [0,4].
VoxelGrid l_shape_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double x_notch,
                       double y_notch, const Resolution& res);

/// Voxel mask from text: a header "nx ny nz hx hy hz" then nz slices of ny rows of nx chars
/// ('1'/'#' brick, '0'/'.' empty), slice k = 0 first, row j = 0 first. '%' starts a comment.
VoxelGrid read_voxel_mask(const std::string& path);
VoxelGrid parse_voxel_mask(const std::string& text, const std::string& source_name);

/// Builds the brick mesh of the mask: nodes merged, numbered i + (nx+1)*(j + (ny+1)*k) order
/// restricted to used nodes. Throws InputError if the mask is empty or sizes are not > 0.
HexMesh build_hex_mesh(const VoxelGrid& grid);

}  // namespace mssfem::mesh
