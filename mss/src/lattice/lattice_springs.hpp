#pragma once
// Springs of a full box lattice, stored per direction (internal to mssfem_mss): the layout of the
// fused explicit step when every node is a lattice point numbered i + ni (j + nj k) and every
// spring joins two lattice neighbours (a `box_grid` mesh of equal bricks). Each upper node
// q = p + off[d] is then a fixed offset from the lower node p: the sweep reads positions and adds
// forces in contiguous runs (vector loads, no gathers or index arrays).
#include <omp.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <memory>
#include <vector>

#include "mssfem/mss/forces/springs.hpp"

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

/// The vector instructions the lattice sweeps use on this CPU (generic when MSSFEM_NO_AVX2=1).
enum class SimdLevel { generic, avx2, avx512 };
SimdLevel simd_level();

/// The variant of a kernel for simd_level().
template <class Fn>
Fn for_simd_level(Fn avx512, Fn avx2, Fn generic) {
  const SimdLevel l = simd_level();
  return l == SimdLevel::avx512 ? avx512 : l == SimdLevel::avx2 ? avx2 : generic;
}

/// Calls sweep(a, b) on each thread of an OpenMP team for its node range [a, b) of [0, n), the
/// ranges starting at multiples of `block`; a thread only when each holds several planes of work
/// (`span` nodes: the halo is one plane).
template <class Sweep>
void for_thread_ranges(int n, int span, int block, Sweep&& sweep) {
  const int blocks = (n + block - 1) / block;
  const int threads = std::max(1, std::min(omp_get_max_threads(), blocks * block / (4 * span + 1)));
#pragma omp parallel num_threads(threads)
  {
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    const auto at = [&](int k) {
      return std::min(n, static_cast<int>(static_cast<long long>(blocks) * k / nt) * block);
    };
    sweep(at(t), at(t + 1));
  }
}

}  // namespace mssfem::mss
