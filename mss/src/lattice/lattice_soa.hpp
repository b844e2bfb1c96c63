#pragma once
// Structure-of-arrays explicit step on a brick lattice (internal to mssfem_mss; the layout of
// ExplicitStepper). The mesh's nodes are points of a rectilinear lattice of ni x nj x nk points
// (a box_grid, or a voxel mask: lattice points outside the mesh are holes with zero stiffness,
// mass and state). Positions, velocities, inverse masses and external forces are one array per
// axis over the lattice; the stiffnesses are blocked by 8 nodes: kb[(p / 8) dirs 8 + 8 d + p % 8]
// is the spring p -> p + off[d]. A chunk of 8 lower nodes then reads its own x, y, z and, per
// direction, the 8 upper nodes' x, y, z as plain vector loads (no de-interleaving), and its
// directions' stiffnesses as one contiguous run of cache lines. The bricks whose corner 0 is one
// of the 8 nodes are evaluated in the same chunk, vectorised across bricks: corner a of the brick
// at lattice node p is node p + corner[a].
#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "lattice/lattice_springs.hpp"
#include "mssfem/mss/forces/corrective.hpp"

namespace mssfem::mss {

/// Thread ranges of the sweep start at multiples of this many lattice points.
constexpr int kLatticeBlock = 256;

struct LatticeSoA {
  int n = 0;     ///< lattice points (holes included)
  int len = 0;   ///< length of every per-axis array: n rounded up to 8, plus span + 8 of zeros
  int dirs = 0;  ///< spring directions
  int span = 0;  ///< largest offset of a spring or a brick corner, lattice points
  std::array<int, LatticeSprings::kMaxDirections> off{};    ///< upper - lower point, per direction
  std::array<double, LatticeSprings::kMaxDirections> L0{};  ///< rest length per direction, m
  std::vector<double> kb;  ///< (len / 8 + 16) x dirs x 8 blocked stiffnesses, N/m (0: none)
  std::vector<int> point;  ///< #mesh nodes: the lattice point of each node
  std::vector<unsigned char> live;  ///< len / 8: 1 if one of the chunk's 8 points is a node

  // Corrective forces (model.md section 4), every brick the same size; none when !bricks.
  bool bricks = false;
  CorrectiveRule rule = CorrectiveRule::none;
  std::array<int, 8> corner{};                 ///< corner a's offset from corner 0, lattice points
  std::array<double, 3> inv_L{}, area{};       ///< 1 / L_i (1/m) and A_i (m^2) of the rest brick
  double inv_V = 0, lambda = 0, mu = 0;        ///< 1 / (L_x L_y L_z), Lame parameters (Pa)
  std::array<std::array<double, 3>, 3> c{};    ///< c_ij (row i loaded, column j corrected)
  std::vector<double> active;                  ///< len: 1 at corner 0 of a brick, else 0
  std::array<std::vector<double>, 3> applied;  ///< rule `applied`: F_i per brick point, N (len)
  double load_scale = 1;                       ///< multiplies `applied`
};

/// The lattice layout of springs (and, if `corrective` acts, its bricks) on `rest` (flat 3N, m),
/// or null when the nodes are not distinct lattice points (or fill under 1/8 of their lattice,
/// node_lattice.hpp),
/// a spring is not between lattice neighbours, one direction has unequal rest lengths, or the
/// bricks are not lattice cells of one size and one c_ij, corners ordered by model.md's signs.
std::unique_ptr<LatticeSoA> lattice_soa(const Eigen::VectorXd& rest, const SpringSet& springs,
                                        const CorrectiveSet* corrective, double load_scale);

/// Per-axis arrays of length `len` (entries of holes and padding zero): x, v (in/out), minv,
/// f_ext (in). Optional outputs: `force` (len per axis) gets f(x) before the update (only in
/// the chunks of 8 points flagged in `force_chunks`, if given), `energy` (len) the spring energy
/// of each lower node's springs at x (sum it in order for W(x)).
struct SoAState {
  std::array<double*, 3> x{}, v{};
  std::array<const double*, 3> minv{}, f_ext{};
  double alpha = 0;  ///< mass-proportional damping, 1/s: v += dt (minv (f + f_ext) - alpha v)
  std::array<double*, 3> force{};
  const unsigned char* force_chunks = nullptr;  ///< len / 8 flags, or null: every chunk
  double* energy = nullptr;
};

/// One symplectic Euler step: v += dt (minv (f(x) + f_ext) - alpha v), x += dt v, f the spring
/// forces (model.md section 1) plus the corrective forces (section 4). Each node's force sums
/// the same terms in the same order for any thread count; the padding stays zero.
void lattice_soa_symplectic_euler(const LatticeSoA& L, const SoAState& s, double dt);

/// Bytes it reads and writes: k per slot (8), x and v read and written (96 per point), minv and
/// f_ext read (48 per point), with bricks the active flag (8 per point).
double lattice_soa_step_bytes(const LatticeSoA& L);

}  // namespace mssfem::mss
