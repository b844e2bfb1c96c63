#include "mssfem/mesh/surface.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/winding.hpp"

namespace mssfem::mesh {
namespace {
// OpenMP queries that also compile without OpenMP (the fuzz build): one thread then.
#ifdef _OPENMP
int thread_num() { return omp_get_thread_num(); }
int max_threads() { return omp_get_max_threads(); }
#else
int thread_num() { return 0; }
int max_threads() { return 1; }
#endif
}  // namespace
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

namespace {

/// The inputs voxelize refuses (InputError): no triangles, a brick size <= 0 or not finite, a
/// tolerance < 0 or refine_beta <= 1, a triangle with a vertex index out of range.
void check_voxelize_input(const TriangleSurface& s, const Eigen::Vector3d& h,
                          const VoxelizeOptions& options) {
  if (s.triangles.rows() == 0) throw InputError("voxelize: the surface has no triangles");
  for (int d = 0; d < 3; ++d)
    if (!(h[d] > 0.0) || !std::isfinite(h[d])) {
      std::ostringstream m;
      m << "voxelize: brick size " << h[d] << " along "
        << "xyz"[d] << " (must be > 0)";
      throw InputError(m.str());
    }
  for (double tol : {options.tolerance, options.refine_tolerance})
    if (!(tol >= 0.0) || !std::isfinite(tol))
      throw InputError("voxelize: tolerance " + std::to_string(tol) + " (must be finite and >= 0)");
  if (!(options.refine_beta > 1.0) || !std::isfinite(options.refine_beta))
    throw InputError("voxelize: refine_beta " + std::to_string(options.refine_beta) +
                     " (must be > 1)");
  const Eigen::Index nv = s.vertices.rows();
  for (Eigen::Index t = 0; t < s.triangles.rows(); ++t)
    for (int e = 0; e < 3; ++e)
      if (s.triangles(t, e) < 0 || s.triangles(t, e) >= nv)
        throw InputError("voxelize: triangle " + std::to_string(t) + " uses vertex " +
                         std::to_string(s.triangles(t, e)) + " (the surface has " +
                         std::to_string(nv) + " vertices)");
}

/// The grid of bricks of size h centred on the bounding box [lo, hi], max(1, ceil(extent / h))
/// cells per axis, every cell off. InputError for a flat box or more than 64 Mi cells.
VoxelGrid grid_over(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                    const Eigen::Vector3d& h) {
  for (int d = 0; d < 3; ++d)
    if (!(hi[d] - lo[d] > 0.0))
      throw InputError(std::string("voxelize: the surface is flat (zero extent along ") + "xyz"[d] +
                       "): it encloses nothing");
  VoxelGrid g;
  g.h = h;
  // Cells per axis and in all, counted in double before any integer cast (no overflow).
  constexpr double kMaxCells = 64.0 * 1024 * 1024;
  double total_d = 1.0;
  std::array<double, 3> nd{};
  for (int d = 0; d < 3; ++d) {
    nd[static_cast<size_t>(d)] = std::max(1.0, std::ceil((hi[d] - lo[d]) / h[d] - 1e-9));
    total_d *= nd[static_cast<size_t>(d)];
  }
  if (!(total_d <= kMaxCells)) {
    std::ostringstream m;
    m << "voxelize: brick size " << h.transpose() << " m on a bounding box "
      << (hi - lo).transpose() << " m gives " << nd[0] << " x " << nd[1] << " x " << nd[2] << " = "
      << total_d << " grid cells (limit 67108864); use a larger brick size";
    throw InputError(m.str());
  }
  long long total = 1;
  for (int d = 0; d < 3; ++d) {
    g.n[static_cast<size_t>(d)] = static_cast<int>(nd[static_cast<size_t>(d)]);
    g.origin[d] = 0.5 * (lo[d] + hi[d]) - 0.5 * g.n[static_cast<size_t>(d)] * h[d];
    total *= g.n[static_cast<size_t>(d)];
  }
  g.on.assign(static_cast<size_t>(total), 0);
  return g;
}

/// What classify_cells evaluated (VoxelizeStats' counters).
struct CellCounts {
  long long exact = 0, far = 0, near_half = 0, brute_cells = 0;
};

/// Sets g.on at every cell whose centre has |winding number| above the threshold, by the brute
/// force (tree null) or the three stages of VoxelizeOptions (docs/voxelizer.md): the tree of
/// Barill et al. 2018, the tree at refine_beta for the cells within `tolerance` of the threshold,
/// and winding_number, the brute force's own function, for those still within
/// `refine_tolerance`. Each cell is computed independently by a fixed traversal: the mask does
/// not depend on the thread count. Progress on stderr (options.progress) is timed from t_start.
CellCounts classify_cells(const TriangleSurface& s, VoxelGrid& g, const FastWindingNumber* tree,
                          const VoxelizeOptions& options,
                          std::chrono::steady_clock::time_point t_start) {
  const Eigen::Vector3d h = g.h;
  const long long total = static_cast<long long>(g.on.size());
  const long long nt = s.triangles.rows();
  const double threshold = 0.5 + 1e-6;  // |w| above it: on (|w|: inward-oriented surfaces too)
  constexpr long long kChunk = 256;
  const long long chunks = (total + kChunk - 1) / kChunk;
  std::atomic<long long> done{0};
  double last_report = 0.0;  // written by thread 0 only
  long long exact = 0, far = 0, near_half = 0, brute_cells = 0;
#pragma omp parallel for schedule(dynamic, 1) reduction(+ : exact, far, near_half, brute_cells)
  for (long long chunk = 0; chunk < chunks; ++chunk) {
    const long long end = std::min(total, (chunk + 1) * kChunk);
    for (long long idx = chunk * kChunk; idx < end; ++idx) {
      const long long i = idx % g.n[0], j = (idx / g.n[0]) % g.n[1], k = idx / (g.n[0] * g.n[1]);
      const Eigen::Vector3d c = g.origin + Eigen::Vector3d((static_cast<double>(i) + 0.5) * h.x(),
                                                           (static_cast<double>(j) + 0.5) * h.y(),
                                                           (static_cast<double>(k) + 0.5) * h.z());
      double w;
      if (!tree) {
        w = winding_number(s, c);  // robust to holes (Jacobson et al. 2013)
        exact += nt;
      } else {
        w = (*tree)(c, &exact, &far);
        if (!(std::abs(std::abs(w) - threshold) > options.tolerance)) {  // NaN re-evaluated too
          ++near_half;
          w = tree->evaluate(c, options.refine_beta, &exact, &far);
          if (!(std::abs(std::abs(w) - threshold) > options.refine_tolerance)) {
            w = winding_number(s, c);
            exact += nt;
            ++brute_cells;
          }
        }
      }
      g.on[static_cast<size_t>(idx)] = std::abs(w) > threshold ? 1 : 0;
    }
    const long long now_done = done.fetch_add(end - chunk * kChunk) + (end - chunk * kChunk);
    if (options.progress && thread_num() == 0) {
      const double t =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
      if (t > 2.0 && t - last_report >= 3.0) {
        last_report = t;
        std::fprintf(stderr, "voxelize: %.0f%% of %lld cells (%d triangles), %.1f s\n",
                     100.0 * static_cast<double>(now_done) / static_cast<double>(total), total,
                     static_cast<int>(nt), t);
      }
    }
  }
  return CellCounts{exact, far, near_half, brute_cells};
}

}  // namespace

VoxelGrid voxelize(const TriangleSurface& s, const Eigen::Vector3d& h, SurfaceReport* report,
                   VoxelizeStats* stats, const VoxelizeOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  check_voxelize_input(s, h, options);
  const SurfaceReport r = analyse(s);
  if (report) *report = r;
  const Eigen::Vector3d lo = s.vertices.colwise().minCoeff();
  const Eigen::Vector3d hi = s.vertices.colwise().maxCoeff();
  VoxelGrid g = grid_over(lo, hi, h);
  const bool brute = options.method == VoxelizeOptions::Method::brute_force;
  std::unique_ptr<FastWindingNumber> tree;
  if (!brute)
    tree = std::make_unique<FastWindingNumber>(s, options.beta, options.leaf_size, options.order);
  const CellCounts n = classify_cells(s, g, tree.get(), options, t_start);
  if (stats) {
    stats->cells = static_cast<long long>(g.on.size());
    stats->near_half_cells = n.near_half;
    stats->brute_force_cells = brute ? stats->cells : n.brute_cells;
    stats->exact_evaluations = n.exact;
    stats->far_evaluations = n.far;
    stats->tree_nodes = tree ? tree->num_nodes() : 0;
    stats->threads = max_threads();
    stats->seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  }
  if (g.count() == 0) {
    std::ostringstream m;
    m << "voxelize: no brick centre lies inside the surface (bounding box " << (hi - lo).transpose()
      << " m, brick size " << h.transpose() << " m, " << r.boundary_edges
      << " boundary edges): the surface encloses nothing or the brick size is larger than the "
         "shape";
    throw InputError(m.str());
  }
  return g;
}

}  // namespace mssfem::mesh
