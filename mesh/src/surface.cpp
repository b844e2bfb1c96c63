#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/surface.hpp"

namespace mssfem::mesh {
namespace {

int find_root(std::vector<int>& parent, int i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

}  // namespace

SurfaceReport analyse(const TriangleSurface& s) {
  SurfaceReport r;
  std::map<std::pair<int, int>, int> edge_use;
  const int nv = static_cast<int>(s.vertices.rows());
  std::vector<int> parent(static_cast<size_t>(nv));
  std::iota(parent.begin(), parent.end(), 0);
  double vol6 = 0.0;
  for (int t = 0; t < s.triangles.rows(); ++t) {
    for (int e = 0; e < 3; ++e) {
      int a = s.triangles(t, e), b = s.triangles(t, (e + 1) % 3);
      parent[static_cast<size_t>(find_root(parent, a))] = find_root(parent, b);
      if (a > b) std::swap(a, b);
      ++edge_use[{a, b}];
    }
    const Eigen::Vector3d p0 = s.vertices.row(s.triangles(t, 0));
    const Eigen::Vector3d p1 = s.vertices.row(s.triangles(t, 1));
    const Eigen::Vector3d p2 = s.vertices.row(s.triangles(t, 2));
    vol6 += p0.dot(p1.cross(p2));  // divergence theorem
  }
  for (const auto& [e, n] : edge_use) {
    if (n == 1) ++r.boundary_edges;
    if (n > 2) ++r.nonmanifold_edges;
  }
  std::vector<char> used(static_cast<size_t>(nv), 0);
  for (int t = 0; t < s.triangles.rows(); ++t)
    for (int e = 0; e < 3; ++e) used[static_cast<size_t>(s.triangles(t, e))] = 1;
  for (int v = 0; v < nv; ++v)
    if (used[static_cast<size_t>(v)] && find_root(parent, v) == v) ++r.components;
  r.enclosed_volume = std::abs(vol6) / 6.0;
  return r;
}

double winding_number(const TriangleSurface& s, const Eigen::Vector3d& p) {
  double omega = 0.0;
  for (int t = 0; t < s.triangles.rows(); ++t) {
    const Eigen::Vector3d a = s.vertices.row(s.triangles(t, 0)).transpose() - p;
    const Eigen::Vector3d b = s.vertices.row(s.triangles(t, 1)).transpose() - p;
    const Eigen::Vector3d c = s.vertices.row(s.triangles(t, 2)).transpose() - p;
    const double la = a.norm(), lb = b.norm(), lc = c.norm();
    // Van Oosterom & Strackee (1983): solid angle of a triangle seen from p.
    const double num = a.dot(b.cross(c));
    const double den = la * lb * lc + a.dot(b) * lc + b.dot(c) * la + c.dot(a) * lb;
    omega += 2.0 * std::atan2(num, den);
  }
  return omega / (4.0 * M_PI);
}

VoxelGrid voxelize(const TriangleSurface& s, const Eigen::Vector3d& h, SurfaceReport* report) {
  if (s.triangles.rows() == 0) throw InputError("voxelize: the surface has no triangles");
  for (int d = 0; d < 3; ++d)
    if (!(h[d] > 0.0) || !std::isfinite(h[d])) {
      std::ostringstream m;
      m << "voxelize: brick size " << h[d] << " along " << "xyz"[d] << " (must be > 0)";
      throw InputError(m.str());
    }
  const SurfaceReport r = analyse(s);
  if (report) *report = r;
  const Eigen::Vector3d lo = s.vertices.colwise().minCoeff();
  const Eigen::Vector3d hi = s.vertices.colwise().maxCoeff();
  for (int d = 0; d < 3; ++d)
    if (!(hi[d] - lo[d] > 0.0))
      throw InputError(std::string("voxelize: the surface is flat (zero extent along ") + "xyz"[d] +
                       "): it encloses nothing");
  VoxelGrid g;
  g.h = h;
  long long total = 1;
  for (int d = 0; d < 3; ++d) {
    const double extent = hi[d] - lo[d];
    g.n[static_cast<size_t>(d)] = std::max(1, static_cast<int>(std::ceil(extent / h[d] - 1e-9)));
    g.origin[d] = 0.5 * (lo[d] + hi[d]) - 0.5 * g.n[static_cast<size_t>(d)] * h[d];
    total *= g.n[static_cast<size_t>(d)];
  }
  if (total > 64LL * 1024 * 1024)
    throw InputError("voxelize: brick size gives " + std::to_string(total) +
                     " grid cells (limit 67108864); use a larger brick size");
  g.on.assign(static_cast<size_t>(total), 0);
#pragma omp parallel for schedule(dynamic, 64)
  for (long long idx = 0; idx < total; ++idx) {
    const long long i = idx % g.n[0], j = (idx / g.n[0]) % g.n[1], k = idx / (g.n[0] * g.n[1]);
    const Eigen::Vector3d c = g.origin + Eigen::Vector3d((static_cast<double>(i) + 0.5) * h.x(),
                                                         (static_cast<double>(j) + 0.5) * h.y(),
                                                         (static_cast<double>(k) + 0.5) * h.z());
    // |w| so that an inward-oriented surface works too; robust to holes (Jacobson et al. 2013).
    g.on[static_cast<size_t>(idx)] = std::abs(winding_number(s, c)) > 0.5 + 1e-6 ? 1 : 0;
  }
  if (g.count() == 0) {
    std::ostringstream m;
    m << "voxelize: no brick centre lies inside the surface (bounding box " << (hi - lo).transpose()
      << " m, brick size " << h.transpose() << " m, " << r.boundary_edges
      << " boundary edges): the surface encloses nothing or the brick size is larger than the shape";
    throw InputError(m.str());
  }
  return g;
}

}  // namespace mssfem::mesh
