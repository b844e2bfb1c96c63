#include "mssfem/mesh/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mesh {
namespace {

void check_sizes(const Eigen::Vector3d& h, const std::array<int, 3>& n, const std::string& what) {
  for (int d = 0; d < 3; ++d) {
    if (n[static_cast<size_t>(d)] <= 0)
      throw InputError(what + ": " + std::to_string(n[static_cast<size_t>(d)]) +
                       " bricks along " + "xyz"[d] + " (must be >= 1)");
    if (!(h[d] > 0.0) || !std::isfinite(h[d])) {
      std::ostringstream m;
      m << what << ": brick size " << h[d] << " along " << "xyz"[d] << " (must be > 0)";
      throw InputError(m.str());
    }
  }
}

// Cell count along an extent, requiring the notch coordinate to land on a brick boundary.
bool on_grid(double value, double lo, double h) {
  const double t = (value - lo) / h;
  return std::abs(t - std::round(t)) < 1e-9;
}

}  // namespace

int VoxelGrid::count() const {
  return static_cast<int>(std::count_if(on.begin(), on.end(), [](char c) { return c != 0; }));
}

Resolution parse_resolution(const std::string& text) {
  Resolution r{};
  std::vector<int> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, 'x')) {
    size_t used = 0;
    int v = 0;
    try {
      v = std::stoi(item, &used);
    } catch (...) {
      used = 0;
    }
    if (item.empty() || used != item.size())
      throw InputError("resolution '" + text + "': expected NXxNYxNZ or N with integers >= 1");
    parts.push_back(v);
  }
  if (parts.size() == 1) parts = {parts[0], parts[0], parts[0]};
  if (parts.size() != 3)
    throw InputError("resolution '" + text + "': expected NXxNYxNZ or N with integers >= 1");
  for (size_t d = 0; d < 3; ++d) {
    if (parts[d] < 1)
      throw InputError("resolution '" + text + "': " + std::to_string(parts[d]) + " bricks along " +
                       "xyz"[d] + " (must be >= 1)");
    r[d] = parts[d];
  }
  // Product in double: three ints can overflow any integer type.
  if (static_cast<double>(r[0]) * r[1] * r[2] > 67108864.0)
    throw InputError("resolution '" + text + "': more than 67108864 bricks");
  return r;
}

VoxelGrid box_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const Resolution& res) {
  VoxelGrid g;
  g.origin = lo;
  g.n = res;
  for (int d = 0; d < 3; ++d) {
    if (!(hi[d] > lo[d])) {
      std::ostringstream m;
      m << "box: extent along " << "xyz"[d] << " is [" << lo[d] << ", " << hi[d]
        << "] (upper bound must exceed lower bound)";
      throw InputError(m.str());
    }
    if (res[static_cast<size_t>(d)] < 1)
      throw InputError(std::string("box: resolution along ") + "xyz"[d] + " is " +
                       std::to_string(res[static_cast<size_t>(d)]) + " (must be >= 1)");
    g.h[d] = (hi[d] - lo[d]) / res[static_cast<size_t>(d)];
  }
  g.on.assign(static_cast<size_t>(res[0]) * res[1] * res[2], 1);
  return g;
}

VoxelGrid l_shape_grid(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double x_notch,
                       double y_notch, const Resolution& res) {
  VoxelGrid g = box_grid(lo, hi, res);
  if (!(x_notch > lo.x() && x_notch < hi.x() && y_notch > lo.y() && y_notch < hi.y())) {
    std::ostringstream m;
    m << "l-shape: notch corner (" << x_notch << ", " << y_notch
      << ") must lie strictly inside the footprint";
    throw InputError(m.str());
  }
  if (!on_grid(x_notch, lo.x(), g.h.x()) || !on_grid(y_notch, lo.y(), g.h.y())) {
    std::ostringstream m;
    m << "l-shape: resolution " << res[0] << "x" << res[1] << "x" << res[2]
      << " does not put a brick boundary at the notch (" << x_notch << ", " << y_notch << ")";
    throw InputError(m.str());
  }
  for (int k = 0; k < res[2]; ++k)
    for (int j = 0; j < res[1]; ++j)
      for (int i = 0; i < res[0]; ++i) {
        const double xc = lo.x() + (i + 0.5) * g.h.x();
        const double yc = lo.y() + (j + 0.5) * g.h.y();
        if (xc > x_notch && yc > y_notch) g.on[static_cast<size_t>(i + res[0] * (j + res[1] * k))] = 0;
      }
  return g;
}

VoxelGrid parse_voxel_mask(const std::string& text, const std::string& source_name) {
  std::stringstream in;
  {
    std::stringstream raw(text);
    std::string line;
    while (std::getline(raw, line)) in << line.substr(0, line.find('%')) << '\n';
  }
  VoxelGrid g;
  long long n[3];
  double h[3];
  if (!(in >> n[0] >> n[1] >> n[2] >> h[0] >> h[1] >> h[2]))
    throw InputError(source_name + ": voxel mask header must be 'nx ny nz hx hy hz'");
  for (int d = 0; d < 3; ++d) {
    if (n[d] < 1 || n[d] > 4096)
      throw InputError(source_name + ": voxel count " + std::to_string(n[d]) + " along " +
                       "xyz"[d] + " (must be 1..4096)");
    g.n[static_cast<size_t>(d)] = static_cast<int>(n[d]);
    g.h[d] = h[d];
  }
  check_sizes(g.h, g.n, source_name);
  const size_t total = static_cast<size_t>(n[0] * n[1] * n[2]);
  if (total > 64u * 1024u * 1024u)
    throw InputError(source_name + ": " + std::to_string(total) + " voxels (limit 67108864)");
  g.on.assign(total, 0);
  size_t filled = 0;
  char c;
  while (filled < total && in >> c) {
    if (c == '1' || c == '#') {
      g.on[filled++] = 1;
    } else if (c == '0' || c == '.') {
      g.on[filled++] = 0;
    } else {
      throw InputError(source_name + ": unexpected character '" + std::string(1, c) +
                       "' in voxel mask (allowed: 1 # 0 .)");
    }
  }
  if (filled < total)
    throw InputError(source_name + ": voxel mask has " + std::to_string(filled) +
                     " cells, header announces " + std::to_string(total));
  if (in >> c) throw InputError(source_name + ": voxel mask has more cells than its header says");
  if (g.count() == 0) throw InputError(source_name + ": voxel mask is empty (no brick is on)");
  return g;
}

VoxelGrid read_voxel_mask(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError("voxel mask '" + path + "': cannot open file");
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_voxel_mask(ss.str(), "voxel mask '" + path + "'");
}

HexMesh build_hex_mesh(const VoxelGrid& g) {
  check_sizes(g.h, g.n, "voxel grid");
  const long long nx = g.n[0], ny = g.n[1], nz = g.n[2];
  if (g.on.size() != static_cast<size_t>(nx * ny * nz))
    throw InputError("voxel grid: mask has " + std::to_string(g.on.size()) + " flags for " +
                     std::to_string(nx * ny * nz) + " cells");
  const int nb = g.count();
  if (nb == 0) throw InputError("voxel grid: empty mask (no brick is on)");
  const long long gx = nx + 1, gy = ny + 1;
  const auto grid_node = [&](long long i, long long j, long long k) { return i + gx * (j + gy * k); };
  std::vector<int> node_id(static_cast<size_t>(gx * gy * (nz + 1)), -1);
  HexMesh m;
  m.bricks.resize(nb, 8);
  m.sizes.resize(nb, 3);
  m.ijk.resize(nb, 3);
  // First pass: mark used grid nodes; number them in grid order (deterministic).
  for (long long k = 0; k < nz; ++k)
    for (long long j = 0; j < ny; ++j)
      for (long long i = 0; i < nx; ++i)
        if (g.at(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k)))
          for (int a = 0; a < 8; ++a)
            node_id[static_cast<size_t>(grid_node(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1)))] = 0;
  int nn = 0;
  for (auto& id : node_id)
    if (id == 0) id = nn++;
  m.nodes.resize(nn, 3);
  for (long long k = 0; k <= nz; ++k)
    for (long long j = 0; j <= ny; ++j)
      for (long long i = 0; i <= nx; ++i) {
        const int id = node_id[static_cast<size_t>(grid_node(i, j, k))];
        if (id >= 0)
          m.nodes.row(id) = g.origin + Eigen::Vector3d(static_cast<double>(i) * g.h.x(),
                                                       static_cast<double>(j) * g.h.y(),
                                                       static_cast<double>(k) * g.h.z());
      }
  int b = 0;
  for (long long k = 0; k < nz; ++k)
    for (long long j = 0; j < ny; ++j)
      for (long long i = 0; i < nx; ++i) {
        if (!g.at(static_cast<int>(i), static_cast<int>(j), static_cast<int>(k))) continue;
        for (int a = 0; a < 8; ++a)
          m.bricks(b, a) = node_id[static_cast<size_t>(grid_node(i + (a & 1), j + ((a >> 1) & 1), k + ((a >> 2) & 1)))];
        m.sizes.row(b) = g.h.transpose();
        m.ijk.row(b) << static_cast<int>(i), static_cast<int>(j), static_cast<int>(k);
        ++b;
      }
  return m;
}

}  // namespace mssfem::mesh
