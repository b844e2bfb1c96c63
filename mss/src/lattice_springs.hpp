#pragma once
// Springs of a full box lattice, stored per direction (internal to mssfem_mss): the layout of the
// fused explicit step when every node is a lattice point numbered i + ni (j + nj k) and every
// spring joins two lattice neighbours (a `box_grid` mesh of equal bricks). Each upper node
// q = p + off[d] is then a fixed offset from the lower node p: the sweep reads positions and adds
// forces in contiguous runs (vector loads, no gathers or index arrays).
#include <Eigen/Core>
#include <array>
#include <memory>
#include <vector>

#include "mssfem/mss/springs.hpp"

namespace mssfem::mss {

struct LatticeSprings {
  static constexpr int kMaxDirections = 13;  // half of the 26-neighbourhood
  int n = 0;                                 ///< nodes (= ni nj nk)
  int dirs = 0;                              ///< directions holding springs
  int span = 0;                              ///< largest offset, nodes
  std::array<int, kMaxDirections> off{};     ///< upper node - lower node, per direction
  std::array<double, kMaxDirections> L0{};   ///< rest length per direction, m
  std::vector<double>
      k;  ///< dirs x n, k[d n + p]: stiffness of spring p -> p + off[d], N/m (0: none)
};

/// The lattice layout of `springs` on `rest` (flat 3N, metres), or null if the nodes are not a
/// full lattice in grid order, a spring is not between lattice neighbours, one direction has
/// unequal rest lengths, or the slots would exceed 1.5 times the springs. Springs joining the
/// same pair are summed (same rest length: the force is linear in k).
std::unique_ptr<LatticeSprings> lattice_springs(const Eigen::VectorXd& rest,
                                                const SpringSet& springs);

/// One fused symplectic Euler step with springs only (MassSpringModel::symplectic_euler_step):
/// v += dt minv (f(x) + f_ext), x += dt v, all flat 3N. Bitwise independent of the thread count.
void lattice_symplectic_euler(const LatticeSprings& L, double* x, double* v, double dt,
                              const double* minv, const double* f_ext);

/// Bytes it reads and writes: k per slot (8), x and v read and written (96 per node), minv and
/// f_ext read (48 per node).
double lattice_step_bytes(const LatticeSprings& L);

}  // namespace mssfem::mss
