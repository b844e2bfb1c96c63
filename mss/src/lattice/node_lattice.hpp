#pragma once
// The rectilinear lattice a mesh's nodes lie on (internal to mssfem_mss): the distinct
// coordinates per axis and each node's lattice point. Shared by the lattice multigrid
// (multigrid.cpp) and ExplicitStepper's layout (lattice_soa_layout.cpp).
#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace mssfem::mss {

struct NodeLattice {
  std::array<std::vector<double>, 3> coord;  ///< distinct coordinates per axis, increasing, m
  std::vector<int> node;                     ///< lattice point i + n0 (j + n1 k) -> node, or -1
  std::vector<std::array<int, 3>> index;     ///< node -> lattice index
  int n(int a) const { return static_cast<int>(coord[static_cast<size_t>(a)].size()); }
  long long point(int i, int j, int k) const {
    return i + static_cast<long long>(n(0)) * (j + static_cast<long long>(n(1)) * k);
  }
};

/// The lattice of the #N by 3 nodes X (m; coordinates equal within 1e-9 of the extent share a
/// plane). Throws InputError, its message starting with `caller`, when there are no nodes, more
/// than 8 lattice points per node (not a lattice, or one too sparse), or two nodes at one point.
NodeLattice node_lattice(const Eigen::MatrixX3d& X, const std::string& caller);

}  // namespace mssfem::mss
