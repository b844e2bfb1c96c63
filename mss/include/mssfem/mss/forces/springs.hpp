#pragma once
// Spring sets of the mass-spring models (model.md sections 2-4): Baudet bricks (eq. 8, 10; cube
// eq. 9), Baudet rectangles (eq. 3), Van Gelder triangles (eq. 1) and tetrahedra.
#include <Eigen/Core>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/material.hpp"

namespace mssfem::mss {

/// #S springs: node pairs, stiffness k (N/m) and rest length L0 (m). A spring pulls with
/// k (|x_q - x_p| - L0) along (x_q - x_p)/|x_q - x_p| (model.md section 1).
struct SpringSet {
  Eigen::Matrix<int, Eigen::Dynamic, 2, Eigen::RowMajor> nodes;  ///< #S by 2 (p, q), p < q
  Eigen::VectorXd k;                                             ///< #S stiffness, N/m
  Eigen::VectorXd rest_length;                                   ///< #S rest length, m
  int num_springs() const { return static_cast<int>(k.size()); }
};

/// A 2D mesh of axis-aligned rectangles (plane stress, unit thickness). Corner a = sx + 2 sy.
struct RectMesh {
  Eigen::MatrixX2d nodes;                                        ///< #N by 2 rest positions
  Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor> cells;  ///< #C by 4 corner nodes
  Eigen::MatrixX2d sizes;                                        ///< #C by 2 (l0, h0)
  int num_nodes() const { return static_cast<int>(nodes.rows()); }
  int num_cells() const { return static_cast<int>(cells.rows()); }
};

/// A regular nx by ny grid of rectangles covering [0,lx] x [0,ly]; node i + (nx+1) j.
RectMesh rect_grid(double lx, double ly, int nx, int ny);

// E, nu and rho are checked by mesh::validate (mesh/material.hpp) before any model limit.
/// Checks every brick: sizes > 0 and finite, corners at rest consistent with the sizes (not
/// degenerate, not inverted). Throws InputError naming the brick.
void validate_bricks(const mesh::HexMesh& mesh);

/// Eq. (10) stiffnesses of one brick (model.md section 4): edges along x, y, z and diagonal.
struct BrickStiffness {
  Eigen::Vector3d k_edge;  ///< k_i for the 4 edges along axis i, N/m
  double k_diag = 0;       ///< k_d for each of the 4 inner diagonals, N/m
};
BrickStiffness baudet_brick_stiffness(const Eigen::Vector3d& L, double E, double nu);

/// Largest rest size along axis i for which eq. (10) keeps k_i > 0, given the other two sizes;
/// 0 when no size does (nu <= baudet_min_nu of the brick with that size).
double baudet_max_edge_length(double j, double k, double nu);

/// The smallest Poisson's ratio for which eq. (10) keeps all three edge stiffnesses of a brick
/// with sizes L positive: k_i > 0 <=> nu > (l_i^2 D - 6 l_j^2 l_k^2) / (6 l_j^2 l_k^2 +
/// (l_j^2 + l_k^2) D), D = |L|^2 (the numerator is linear in nu); -1/4 for a cube.
double baudet_min_nu(const Eigen::Vector3d& L);

/// What to do when eq. (10) gives an edge stiffness <= 0 (model.md section 5).
/// `allow` builds silently (e.g. nu < -1/4 for a cube, whose edge springs are then negative but
/// whose infinitesimal E, nu, K stay exact).
enum class NegativeStiffness { reject, warn, allow };
inline constexpr Choice<NegativeStiffness> kNegativeStiffnessChoices[] = {
    {NegativeStiffness::reject, "reject", "refuse a spring of stiffness <= 0, naming its brick"},
    {NegativeStiffness::warn, "warn", "build it and warn on stderr"},
    {NegativeStiffness::allow, "allow", "build it silently"}};
inline constexpr Choices<NegativeStiffness> kNegativeStiffness{"negative-stiffness policy",
                                                               kNegativeStiffnessChoices};

/// Baudet M2 springs (12 edges + 4 inner diagonals per brick), shared springs merged with summed
/// stiffness in order of first appearance (brick by brick). A brick whose eq. (10) edge
/// stiffness is <= 0 throws InputError naming it and the limit (or warns on stderr).
SpringSet baudet_springs(const mesh::HexMesh& mesh, double E, double nu,
                         NegativeStiffness policy = NegativeStiffness::reject);

/// One spring of one brick, between its local corners a and b (0..7, a = sx + 2 sy + 4 sz):
/// stiffness k (N/m) and rest length (m). A model's springs are the union of its bricks'; the
/// merged SpringSet sums the stiffness of a pair shared by several bricks (model.md section 4).
struct BrickSpring {
  int a = 0, b = 0;
  double k = 0;            ///< N/m
  double rest_length = 0;  ///< m
};
/// The 16 springs of Baudet brick b in their merge order: the 12 edges (eq. 10), 4 along each
/// axis, then the 4 inner diagonals (eq. 8). Applies `policy` to a non-positive eq. (10) edge
/// stiffness (InputError naming the brick and the limit). The brick must be valid
/// (validate_bricks).
std::array<BrickSpring, 16> baudet_brick_springs(
    const mesh::HexMesh& mesh, int b, double E, double nu,
    NegativeStiffness policy = NegativeStiffness::reject);
/// Van Gelder springs of brick b (see vangelder_springs_3d): the 6 edges of each tetrahedron of
/// its split in order, k = E V_T / c^2 each (an edge of several tetrahedra appears once per
/// tetrahedron; their sum is the brick's share).
std::vector<BrickSpring> vangelder_brick_springs(const mesh::HexMesh& mesh, int b, double E,
                                                 int tets_per_brick = 6);
/// Springs between local corner pairs of every brick, merged: a spring shared by several bricks
/// is one spring whose stiffness is the sum of theirs (model.md section 4), in order of first
/// appearance. k(brick, i) is the stiffness of pairs[i] in that brick (N/m; every pair is kept,
/// even at k = 0, so the pattern holds every pair). Rest lengths from the rest positions.
SpringSet brick_pair_springs(const mesh::HexMesh& mesh,
                             const std::vector<std::array<int, 2>>& pairs,
                             const std::function<double(int brick, int pair)>& k);

/// Baudet 2D rectangle springs (eq. 3): 4 edges + 2 diagonals per rectangle, merged.
SpringSet baudet_springs_2d(const RectMesh& mesh, double E, double nu,
                            NegativeStiffness policy = NegativeStiffness::reject);

/// Van Gelder 3D springs: k_c = E sum_T V_T / c^2 over the tetrahedra sharing edge c; each brick
/// split into 6 Kuhn tetrahedra along the diagonal 0-7, or 5 with parity (i+j+k) % 2 from
/// mesh.ijk (parity 0 if ijk is empty). nu is only validated (the 3D formula has none).
SpringSet vangelder_springs_3d(const mesh::HexMesh& mesh, double E, double nu,
                               int tets_per_brick = 6);

/// Van Gelder 2D springs (eq. 1): k_c = sum_i [E/(1+nu) |T_i|/c^2 +
/// E nu/(1-nu^2) (a_i^2 + b_i^2 - c^2)/(8 |T_i|)] over the triangles sharing edge c.
SpringSet vangelder_springs_2d(const Eigen::MatrixX2d& nodes, const Eigen::MatrixX3i& triangles,
                               double E, double nu);

/// The tetrahedra (local corner indices 0..7) of a brick split used by vangelder_springs_3d.
std::vector<std::array<int, 4>> brick_tetrahedra(int tets_per_brick, int parity);

/// Embeds 2D nodes in 3D (z = 0).
Eigen::MatrixX3d embed_2d(const Eigen::MatrixX2d& nodes);

}  // namespace mssfem::mss
