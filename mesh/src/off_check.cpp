// Validation of an OFF file before CGAL 5.5's reader sees it. CGAL trusts the file: it reserves
// the announced counts, resizes each face to its announced size, casts doubles to size_t and
// unsigned char, and indexes colour and texture entries without bounds checks. Everything CGAL
// would do undefined or unbounded with is refused here with a message naming the line. The
// scanning mirrors CGAL's (File_header_OFF operator>> and File_scanner_OFF's ASCII path): the
// header keyword, then each vertex and face is one line read after skipping white space and
// '#' comment lines, with a '#' ending the line.
#include <cctype>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "surface_checks.hpp"

namespace mssfem::mesh::detail {
namespace {

// CGAL's skip_comment_OFF: white space and '#' lines.
void skip_comments(std::istream& in) {
  char c = 0;
  while (in >> c && c == '#') {
    std::string rest;
    std::getline(in, rest);
  }
  if (in) in.putback(c);
}

// One vertex or face record as CGAL reads it: the numbers before any '#'.
bool next_record(std::istream& in, std::vector<double>& entries) {
  skip_comments(in);
  std::string line;
  if (!std::getline(in, line)) return false;
  if (const auto hash = line.find('#'); hash != std::string::npos) line.resize(hash);
  std::istringstream ls(line);
  entries.clear();
  for (double d = 0; ls >> d;) entries.push_back(d);  // CGAL::IO::iformat(double) is >> on GCC
  return true;
}

bool is_index(double d, double limit) { return d >= 0 && d < limit && std::floor(d) == d; }

// Colour entries after the geometry of a COFF record: CGAL reads 1 (a colour-map index, 0..148),
// 3 or 4 numbers (integers 0..255 or fractions 0..1), and indexes them without checks.
void check_colour(const std::vector<double>& e, std::size_t first, const std::string& where) {
  const std::size_t n = e.size() - first;
  if (n == 0) return;
  if (n == 1) {
    if (!is_index(e[first], 149))
      throw InputError(where + ": colour-map index " + std::to_string(e[first]) +
                       " outside 0..148");
    return;
  }
  if (n != 3 && n != 4)
    throw InputError(where + ": " + std::to_string(n) +
                     " colour entries (expected 0, 1, 3 or 4)");
  bool integers = true;
  for (std::size_t i = first; i < first + 3; ++i) integers = integers && std::floor(e[i]) == e[i];
  const double top = integers ? 255 : 1;
  for (std::size_t i = first; i < first + 3; ++i)
    if (!(e[i] >= 0 && e[i] <= top))
      throw InputError(where + ": colour component " + std::to_string(e[i]) + " outside 0.." +
                       (integers ? "255" : "1"));
}

}  // namespace

void check_off(const std::string& path, unsigned long long size, const std::string& where) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where + ": cannot open file");
  // Header keyword: [ST][C][N][4][n]OFF or SKEL.
  skip_comments(in);
  std::string keyword;
  for (char c = 0; keyword.size() < 41 && in.get(c) && std::isalnum(static_cast<unsigned char>(c));)
    keyword += c;
  if (keyword != "OFF" && keyword != "COFF" && keyword != "NOFF" && keyword != "CNOFF")
    throw InputError(where + ": header '" + keyword.substr(0, 12) +
                     "' is not one of the OFF variants mssfem reads (OFF, COFF, NOFF, CNOFF)");
  const std::string prefix = keyword.substr(0, keyword.size() - 3);
  const bool colours = prefix.find('C') != std::string::npos;
  const bool normals = prefix.find('N') != std::string::npos;
  skip_comments(in);
  if (in.peek() != EOF && !std::isdigit(in.peek())) {
    std::string word;
    in >> word;
    if (word.rfind("BINARY", 0) == 0)
      throw InputError(where + ": binary OFF is not supported (use ASCII OFF, STL, OBJ or PLY)");
    return;  // CGAL refuses it
  }
  long long nv = -1, nf = -1, ne = -1;
  if (!(in >> nv >> nf >> ne) || nv < 0 || nf < 0 || ne < 0)
    throw InputError(where + ": OFF counts line is not three non-negative integers");
  // A vertex line holds at least "0 0 0" and a face line at least one digit.
  const auto file = static_cast<long long>(size);
  if (nv > file || nf > file || 5 * nv + 2 * nf > file + 1)
    throw InputError(where + ": header announces " + std::to_string(nv) + " vertices and " +
                     std::to_string(nf) + " faces, more than the file's " +
                     std::to_string(size) + " bytes can hold");
  // CGAL computes 2 ne and 2.1 (nv + nf + 10) in int: keep every count below 2^28.
  constexpr long long max_count = 1LL << 28;
  if (nv >= max_count || nf >= max_count || ne >= max_count)
    throw InputError(where + ": OFF counts " + std::to_string(nv) + " " + std::to_string(nf) +
                     " " + std::to_string(ne) + " exceed 2^28");
  // CGAL reads the first record right after the counts, on the same line if anything follows.
  std::vector<double> e;
  const std::size_t geometry = normals ? 6 : 3;
  std::size_t vertex_entries = 0;
  std::size_t face_colours = 0;
  for (long long v = 0; v < nv; ++v) {
    const std::string at = where + ": vertex " + std::to_string(v);
    // A missing record is refused here: CGAL would read colours of an empty COFF record.
    if (!next_record(in, e))
      throw InputError(at + " of " + std::to_string(nv) + " is missing (file ends)");
    if (e.size() < geometry)
      throw InputError(at + " has " + std::to_string(e.size()) + " numbers (expected " +
                       std::to_string(geometry) + ")");
    if (colours) {
      // CGAL's "has vertex colours" flag is sticky: every vertex must carry the same count.
      if (v > 0 && e.size() != vertex_entries)
        throw InputError(at + " has " + std::to_string(e.size()) + " numbers, vertex 0 has " +
                         std::to_string(vertex_entries));
      vertex_entries = e.size();
      check_colour(e, geometry, at);
    }
  }
  const auto limit = static_cast<double>(nv);
  for (long long f = 0; f < nf; ++f) {
    const std::string at = where + ": face " + std::to_string(f);
    if (!next_record(in, e) || e.empty())
      throw InputError(at + " of " + std::to_string(nf) + " is missing or has no numbers");
    if (!is_index(e[0], static_cast<double>(e.size())))
      throw InputError(at + " announces " + std::to_string(e[0]) + " vertices but lists " +
                       std::to_string(e.size() - 1));
    const auto k = static_cast<std::size_t>(e[0]);
    for (std::size_t i = 1; i <= k; ++i)
      if (!is_index(e[i], limit))
        throw InputError(at + " refers to vertex " + std::to_string(e[i]) + " of " +
                         std::to_string(nv));
    if (colours) {
      if (f > 0 && e.size() - (k + 1) != face_colours)
        throw InputError(at + " has " + std::to_string(e.size() - (k + 1)) +
                         " colour entries, face 0 has " + std::to_string(face_colours));
      face_colours = e.size() - (k + 1);
      check_colour(e, k + 1, at);
    }
  }
}

}  // namespace mssfem::mesh::detail
