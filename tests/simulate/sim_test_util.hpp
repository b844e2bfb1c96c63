#pragma once
// Small closed surfaces for the simulate tests.
#include <Eigen/Core>
#include <cmath>
#include <filesystem>
#include <string>

#include "mssfem/mesh/surface.hpp"

namespace sim_test {

/// UV sphere of radius r about c, outward triangles, closed (poles shared).
inline mssfem::mesh::TriangleSurface sphere(double r, int nlat, int nlon,
                                            const Eigen::Vector3d& c = Eigen::Vector3d::Zero()) {
  mssfem::mesh::TriangleSurface s;
  const int nv = 2 + (nlat - 1) * nlon;
  s.vertices.resize(nv, 3);
  s.vertices.row(0) = (c + Eigen::Vector3d(0, 0, r)).transpose();
  s.vertices.row(nv - 1) = (c - Eigen::Vector3d(0, 0, r)).transpose();
  for (int i = 1; i < nlat; ++i)
    for (int j = 0; j < nlon; ++j) {
      const double th = M_PI * i / nlat, ph = 2 * M_PI * j / nlon;
      s.vertices.row(1 + (i - 1) * nlon + j) =
          (c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th))).transpose();
    }
  std::vector<Eigen::Vector3i> t;
  auto id = [&](int i, int j) { return 1 + (i - 1) * nlon + (j % nlon); };
  for (int j = 0; j < nlon; ++j) t.push_back({0, id(1, j), id(1, j + 1)});
  for (int i = 1; i < nlat - 1; ++i)
    for (int j = 0; j < nlon; ++j) {
      t.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      t.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  for (int j = 0; j < nlon; ++j) t.push_back({nv - 1, id(nlat - 1, j + 1), id(nlat - 1, j)});
  s.triangles.resize(static_cast<Eigen::Index>(t.size()), 3);
  for (size_t k = 0; k < t.size(); ++k) s.triangles.row(static_cast<Eigen::Index>(k)) = t[k].transpose();
  return s;
}

/// Closed box surface [lo, hi] (12 triangles, outward).
inline mssfem::mesh::TriangleSurface box(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  mssfem::mesh::TriangleSurface s;
  s.vertices.resize(8, 3);
  for (int a = 0; a < 8; ++a)
    s.vertices.row(a) << ((a & 1) ? hi.x() : lo.x()), ((a & 2) ? hi.y() : lo.y()), ((a & 4) ? hi.z() : lo.z());
  s.triangles.resize(12, 3);
  s.triangles << 0, 2, 3, 0, 3, 1,  // z = lo
      4, 5, 7, 4, 7, 6,             // z = hi
      0, 1, 5, 0, 5, 4,             // y = lo
      2, 6, 7, 2, 7, 3,             // y = hi
      0, 4, 6, 0, 6, 2,             // x = lo
      1, 3, 7, 1, 7, 5;             // x = hi
  return s;
}

inline std::string fresh_dir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("mssfem_sim_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

}  // namespace sim_test
