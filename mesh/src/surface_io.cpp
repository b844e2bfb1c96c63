// Surface reading through CGAL's polygon-soup I/O (OFF, STL, OBJ, PLY).
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/surface.hpp"

#include "surface_checks.hpp"

namespace mssfem::mesh {
namespace {

// Checks of what CGAL's readers trust: a binary STL shorter than its triangle count, and the
// whole of an OFF or PLY file (off_check.cpp, ply_check.cpp: counts larger than the file could
// hold, list sizes, casts and unchecked indexing). Throws InputError naming the file.
void check_header(const std::string& path, const std::string& ext, const std::string& where) {
  const auto size = static_cast<unsigned long long>(std::filesystem::file_size(path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where + ": cannot open file");
  if (ext == ".stl") {
    char head[84] = {};
    in.read(head, sizeof head);
    const bool ascii = std::string(head, 5) == "solid";
    if (in.gcount() == 84) {
      const auto b = [&](int i) {
        return static_cast<unsigned long long>(static_cast<unsigned char>(head[i]));
      };
      const unsigned long long n = b(80) | b(81) << 8 | b(82) << 16 | b(83) << 24;
      const unsigned long long need = 84 + 50 * n;
      if (!ascii && size < need)
        throw InputError(where + ": truncated binary STL (header announces " + std::to_string(n) +
                         " triangles, " + std::to_string(need) + " bytes; the file has " +
                         std::to_string(size) + ")");
      if (!ascii && size > need)
        throw InputError(where + ": binary STL longer than its header announces (" +
                         std::to_string(n) + " triangles, " + std::to_string(need) +
                         " bytes; the file has " + std::to_string(size) +
                         "): the rest would be dropped");
      // CGAL merges equal points through an ordered map, where a NaN is "equal" to any point:
      // refuse non-finite vertex coordinates before it reads them (little-endian floats).
      char tri[50];
      for (unsigned long long t = 0; !ascii && t < n && in.read(tri, sizeof tri); ++t)
        for (int k = 0; k < 9; ++k) {
          float x = 0;
          std::memcpy(&x, tri + 12 + 4 * k, sizeof x);
          if (!std::isfinite(x))
            throw InputError(where + ": binary STL triangle " + std::to_string(t) + " vertex " +
                             std::to_string(k / 3) + " has a non-finite coordinate");
        }
    } else if (!ascii) {
      throw InputError(where + ": truncated binary STL (" + std::to_string(size) +
                       " bytes, less than the 84-byte header)");
    }
    return;
  }
  if (ext == ".off") {
    in.close();
    detail::check_off(path, size, where);
    return;
  }
  if (ext == ".ply") {
    in.close();
    detail::check_ply(path, size, where);
  }
}

}  // namespace

TriangleSurface read_surface(const std::string& path) {
  using Point = CGAL::Simple_cartesian<double>::Point_3;
  const std::string where = "surface '" + path + "'";
  if (!std::filesystem::is_regular_file(path)) throw InputError(where + ": no such file");
  std::string ext = std::filesystem::path(path).extension().string();
  for (auto& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".off" && ext != ".stl" && ext != ".obj" && ext != ".ply")
    throw InputError(where + ": unsupported extension '" + ext + "' (use .off, .stl, .obj, .ply)");
  if (std::filesystem::file_size(path) == 0) throw InputError(where + ": empty file");
  check_header(path, ext, where);
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, points, polygons, CGAL::parameters::verbose(false));
  } catch (const std::exception& e) {
    throw InputError(where + ": unreadable (" + e.what() + ")");
  }
  if (!ok) throw InputError(where + ": unreadable or malformed " + ext.substr(1) + " file");
  if (points.empty() || polygons.empty()) throw InputError(where + ": no vertices or no faces");
  TriangleSurface s;
  s.vertices.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i) {
    s.vertices.row(static_cast<Eigen::Index>(i)) << points[i].x(), points[i].y(), points[i].z();
  }
  if (!s.vertices.allFinite()) throw InputError(where + ": non-finite vertex coordinates");
  std::vector<std::array<int, 3>> tris;
  for (size_t f = 0; f < polygons.size(); ++f) {
    const auto& poly = polygons[f];
    if (poly.size() < 3)
      throw InputError(where + ": face " + std::to_string(f) + " has " +
                       std::to_string(poly.size()) + " vertices (need >= 3)");
    for (size_t v : poly)
      if (v >= points.size())
        throw InputError(where + ": face " + std::to_string(f) + " refers to vertex " +
                         std::to_string(v) + " of " + std::to_string(points.size()));
    for (size_t k = 1; k + 1 < poly.size(); ++k)
      tris.push_back({static_cast<int>(poly[0]), static_cast<int>(poly[k]), static_cast<int>(poly[k + 1])});
  }
  s.triangles.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t t = 0; t < tris.size(); ++t)
    s.triangles.row(static_cast<Eigen::Index>(t)) << tris[t][0], tris[t][1], tris[t][2];
  return s;
}

void write_stl(const std::string& path, const TriangleSurface& s) {
  write_atomically(path, [&](std::ostream& out) {
    out.precision(17);
    out << "solid mssfem\n";
    for (int t = 0; t < s.triangles.rows(); ++t) {
      const Eigen::Vector3d a = s.vertices.row(s.triangles(t, 0));
      const Eigen::Vector3d b = s.vertices.row(s.triangles(t, 1));
      const Eigen::Vector3d c = s.vertices.row(s.triangles(t, 2));
      Eigen::Vector3d n = (b - a).cross(c - a);
      if (n.norm() > 0) n.normalize();
      out << "facet normal " << n.x() << ' ' << n.y() << ' ' << n.z() << "\n outer loop\n";
      for (const auto* p : {&a, &b, &c}) out << "  vertex " << p->x() << ' ' << p->y() << ' ' << p->z() << '\n';
      out << " endloop\nendfacet\n";
    }
    out << "endsolid mssfem\n";
  });
}

}  // namespace mssfem::mesh
