// Surface reading through CGAL's polygon-soup I/O (OFF, STL, OBJ, PLY).
#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>

#include <Eigen/Geometry>
#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/surface.hpp"

namespace mssfem::mesh {
namespace {

// Checks of the headers CGAL trusts: counts larger than the file could hold (CGAL reserves them
// up front), binary STL shorter than its triangle count, PLY properties before any element (an
// out-of-bounds access in CGAL 5.5's PLY reader). Throws InputError naming the file.
void check_header(const std::string& path, const std::string& ext, const std::string& where) {
  const auto size = static_cast<unsigned long long>(std::filesystem::file_size(path));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where + ": cannot open file");
  const auto too_many = [&](const std::string& what, unsigned long long n) {
    if (n > size)
      throw InputError(where + ": header announces " + std::to_string(n) + " " + what +
                       ", more than the file's " + std::to_string(size) + " bytes can hold");
  };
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
    } else if (!ascii) {
      throw InputError(where + ": truncated binary STL (" + std::to_string(size) +
                       " bytes, less than the 84-byte header)");
    }
    return;
  }
  if (ext == ".off") {
    // [ST][C][N][4][n]OFF [BINARY], then (after comments) nv nf ne.
    std::string word, line;
    while (in >> word && word[0] == '#') std::getline(in, line);
    if (word.find("OFF") == std::string::npos) return;    // headerless OFF: CGAL decides
    if (word.find('n') != std::string::npos) in >> word;  // nOFF: dimension
    std::string tok;
    unsigned long long counts[2];
    bool binary = false;
    for (auto& c : counts) {
      while (in >> tok && tok[0] == '#') std::getline(in, line);
      if (tok == "BINARY") {
        binary = true;
        while (in >> tok && tok[0] == '#') std::getline(in, line);
      }
      if (tok.empty() || tok.find_first_not_of("0123456789") != std::string::npos) return;
      try {
        c = std::stoull(tok);
      } catch (...) {
        throw InputError(where + ": OFF count '" + tok + "' is out of range");
      }
      tok.clear();
    }
    too_many("vertices", counts[0]);
    too_many("faces", counts[1]);
    if (binary || word != "OFF") return;
    // Plain ASCII OFF: CGAL casts each face index (read as a double) to size_t, undefined for
    // negative or huge values; check them here. Vertex lines, then face lines "k i1 ... ik".
    std::getline(in, line);  // rest of the counts line
    const auto next_line = [&](std::string& l) {
      while (std::getline(in, l)) {
        const auto b = l.find_first_not_of(" \t\r");
        if (b != std::string::npos && l[b] != '#') return true;
      }
      return false;
    };
    for (unsigned long long v = 0; v < counts[0]; ++v)
      if (!next_line(line)) return;  // CGAL reports the short file
    for (unsigned long long f = 0; f < counts[1]; ++f) {
      if (!next_line(line)) return;
      std::istringstream ls(line);
      double k = 0;
      if (!(ls >> k) || !(k >= 0 && k <= 1e6)) return;
      for (int i = 0; i < static_cast<int>(k); ++i) {
        double idx = 0;
        if (!(ls >> idx)) return;
        if (!(idx >= 0 && idx < static_cast<double>(counts[0])))
          throw InputError(where + ": face " + std::to_string(f) + " refers to vertex " +
                           std::to_string(idx) + " of " + std::to_string(counts[0]));
      }
    }
    return;
  }
  if (ext == ".ply") {
    std::string line;
    bool any_element = false;
    for (int lines = 0; std::getline(in, line) && lines < 10000; ++lines) {
      std::istringstream ls(line);
      std::string key;
      ls >> key;
      if (key == "end_header") return;
      if (key == "element") {
        std::string name, count;
        ls >> name >> count;
        if (count.empty() || count.find_first_not_of("0123456789") != std::string::npos ||
            count.size() > 19)
          throw InputError(where + ": PLY element '" + name + "' has count '" + count +
                           "' (expected a non-negative integer)");
        too_many("'" + name + "' elements", std::stoull(count));
        any_element = true;
      } else if (key == "property" && !any_element) {
        throw InputError(where + ": PLY property before any element in the header");
      }
    }
    throw InputError(where + ": PLY header has no end_header");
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
