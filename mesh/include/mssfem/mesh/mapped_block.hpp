#pragma once
// Mapped hexahedral blocks: a block given by its 8 corner points, subdivided n1 x n2 x n3 by the
// trilinear map of the unit cube (the transfinite map of a hexahedron with straight edges).
// The general-brick meshes of the verification studies (MacNeal-Harder, Cook's membrane,
// distorted patches) and of `run FILE.prm` are built here.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <map>
#include <string>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mesh/trilinear.hpp"

namespace mssfem::mesh {

/// 8 corner points of a block, one row per corner a = sx + 2 sy + 4 sz, metres.
using BlockCorners = trilinear::Corners;

/// The block subdivided into n[0] x n[1] x n[2] bricks: node (i, j, k) at x(i/n0, j/n1, k/n2)
/// (trilinear::point, the trilinear map of the block),
/// node index i + (n0+1)(j + (n1+1) k), brick (i, j, k) index i + n0 (j + n1 k) with ijk set.
/// Box sizes are assigned when every brick is an axis-aligned box (an axis-aligned block gives
/// the same mesh as build_hex_mesh(box_grid(...))). Throws InputError if a count is < 1 or the
/// map is inverted or degenerate anywhere (det J <= 0 at a block corner or the centre: e.g. a
/// corner ordering other than a = sx + 2 sy + 4 sz), naming the corner.
HexMesh mapped_block(const BlockCorners& corners, const std::array<int, 3>& n);

/// A structured grid of n[0] x n[1] x n[2] bricks with node (i, j, k) at node_position(i, j, k)
/// (indices and ijk as mapped_block; box sizes assigned when every brick is a box). Throws
/// InputError for a count < 1 or a brick that mesh::validate rejects (inverted, degenerate).
HexMesh structured_grid(const std::array<int, 3>& n,
                        const std::function<Eigen::Vector3d(int i, int j, int k)>& node_position);

/// The six faces of a grid mesh (built with ijk) as named boundary sets: "s1=0", "s1=1",
/// "s2=0", "s2=1", "s3=0", "s3=1" (the block faces at s_d = 0 or 1).
std::map<std::string, BoundarySet> block_faces(const HexMesh& mesh);

}  // namespace mssfem::mesh
