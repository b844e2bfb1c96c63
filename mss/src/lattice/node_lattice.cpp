// The rectilinear lattice of a mesh's nodes (node_lattice.hpp).
#include "lattice/node_lattice.hpp"

#include <algorithm>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

namespace {
/// Distinct values of v (within tol), increasing.
std::vector<double> planes(std::vector<double> v, double tol) {
  std::sort(v.begin(), v.end());
  std::vector<double> u;
  for (double x : v)
    if (u.empty() || x - u.back() > tol) u.push_back(x);
  return u;
}
}  // namespace

NodeLattice node_lattice(const Eigen::MatrixX3d& X, const std::string& caller) {
  const int N = static_cast<int>(X.rows());
  if (N == 0) throw InputError(caller + ": the mesh has no nodes");
  const double extent = (X.colwise().maxCoeff() - X.colwise().minCoeff()).norm();
  const double tol = 1e-9 * std::max(extent, 1e-300);
  NodeLattice g;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> v(X.col(a).data(), X.col(a).data() + N);
    g.coord[static_cast<size_t>(a)] = planes(std::move(v), tol);
  }
  const double points = static_cast<double>(g.n(0)) * g.n(1) * g.n(2);
  // A jittered mesh has about one plane per node: N^2 points or more. A voxel sphere fills
  // about half of its box.
  if (points > 8.0 * N)
    throw InputError(caller + ": the " + std::to_string(N) + " nodes have " +
                     std::to_string(g.n(0)) + " x " + std::to_string(g.n(1)) + " x " +
                     std::to_string(g.n(2)) +
                     " distinct coordinates, more than 8 lattice points per node: they are not "
                     "on a rectilinear lattice, or on one too sparse");
  g.node.assign(static_cast<size_t>(points), -1);
  g.index.resize(static_cast<size_t>(N));
  for (int p = 0; p < N; ++p) {
    std::array<int, 3> q{};
    for (int a = 0; a < 3; ++a) {
      const auto& c = g.coord[static_cast<size_t>(a)];
      const auto it = std::lower_bound(c.begin(), c.end(), X(p, a) - tol);
      q[static_cast<size_t>(a)] = static_cast<int>(it - c.begin());
    }
    int& slot = g.node[static_cast<size_t>(g.point(q[0], q[1], q[2]))];
    if (slot >= 0)
      throw InputError(caller + ": nodes " + std::to_string(slot) + " and " + std::to_string(p) +
                       " are at the same lattice point");
    slot = p;
    g.index[static_cast<size_t>(p)] = q;
  }
  return g;
}

}  // namespace mssfem::mss
