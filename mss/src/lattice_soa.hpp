#pragma once
// Structure-of-arrays explicit step on a full box lattice (internal to mssfem_mss; the layout of
// ExplicitStepper). Positions, velocities, inverse masses and external forces are one array per
// axis; the stiffnesses are blocked by 8 nodes: kb[(p / 8) dirs 8 + 8 d + p % 8] is the spring
// p -> p + off[d]. A chunk of 8 lower nodes then reads its own x, y, z and, per direction, the
// 8 upper nodes' x, y, z as plain vector loads (no de-interleaving), and its 7 directions'
// stiffnesses as one contiguous run of 7 cache lines.
#include <array>
#include <vector>

#include "lattice_springs.hpp"

namespace mssfem::mss {

struct LatticeSoA {
  int n = 0;     ///< nodes
  int len = 0;   ///< length of every per-axis array: n rounded up to 8, plus span + 8 of zeros
  int dirs = 0;  ///< directions
  int span = 0;  ///< largest offset, nodes
  std::array<int, LatticeSprings::kMaxDirections> off{};    ///< upper - lower node, per direction
  std::array<double, LatticeSprings::kMaxDirections> L0{};  ///< rest length per direction, m
  std::vector<double> kb;  ///< (len / 8 + 16) x dirs x 8 blocked stiffnesses, N/m (0: none)
};

/// The blocked layout of `L`.
LatticeSoA lattice_soa(const LatticeSprings& L);

/// Per-axis arrays of length `len` (entries n..len-1 zero): x, v (in/out), minv, f_ext (in).
struct SoAState {
  std::array<double*, 3> x{}, v{};
  std::array<const double*, 3> minv{}, f_ext{};
};

/// One symplectic Euler step with springs only: v += dt minv (f(x) + f_ext), x += dt v (model.md
/// section 1 spring forces). Bitwise independent of the thread count; the padding stays zero.
void lattice_soa_symplectic_euler(const LatticeSoA& L, const SoAState& s, double dt);

/// Bytes it reads and writes: k per slot (8), x and v read and written (96 per node), minv and
/// f_ext read (48 per node), as lattice_step_bytes.
double lattice_soa_step_bytes(const LatticeSoA& L);

}  // namespace mssfem::mss
