// Validation of a PLY file before CGAL 5.5's reader sees it. CGAL resizes each list to the
// count it reads (a list of 2^32 items from a 100-byte file), casts a floating-point count to
// size_t, indexes properties it assumes exist with a given type (x, y, z as float or double;
// halfedge source and target as uint) and, when assertions are off, dereferences null when they
// do not. The header is parsed as CGAL's PLY_reader::init parses it, then the whole body is
// walked with CGAL's reading rules (ASCII through operator>> into the declared type, chars
// through short; binary as raw bytes in the declared byte order), and every list count is
// bounded by the bytes left in the file.
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "surface_checks.hpp"

namespace mssfem::mesh::detail {
namespace {

enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

bool parse_type(const std::string& s, Type& t) {
  static const struct {
    const char* a;
    const char* b;
    Type t;
  } table[] = {{"char", "int8", Type::int8},        {"uchar", "uint8", Type::uint8},
               {"short", "int16", Type::int16},     {"ushort", "uint16", Type::uint16},
               {"int", "int32", Type::int32},       {"uint", "uint32", Type::uint32},
               {"float", "float32", Type::float32}, {"double", "float64", Type::float64}};
  for (const auto& e : table)
    if (s == e.a || s == e.b) {
      t = e.t;
      return true;
    }
  return false;
}

std::size_t bytes(Type t) {
  switch (t) {
    case Type::int8:
    case Type::uint8: return 1;
    case Type::int16:
    case Type::uint16: return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32: return 4;
    case Type::float64: return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  Type type = Type::float64;  // item type for a list
  bool list = false;
  Type count = Type::uint8;  // list count type
};

struct Element {
  std::string name;
  unsigned long long items = 0;
  std::vector<Property> properties;
};

template <typename T, typename Ascii = T>
bool read_as(std::istream& in, int format, double& value) {
  if (format == 0) {
    Ascii a{};
    if (!(in >> a)) return false;
    value = static_cast<double>(static_cast<T>(a));
    return true;
  }
  unsigned char raw[sizeof(T)];
  if (!in.read(reinterpret_cast<char*>(raw), sizeof(T))) return false;
  if (format == 2)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
  T t;
  std::memcpy(&t, raw, sizeof(T));
  value = static_cast<double>(t);
  return true;
}

// One value as CGAL's PLY_read_number::read<Type> reads it; false when the stream fails.
bool read_value(std::istream& in, int format, Type t, double& v) {
  switch (t) {
    case Type::int8: return read_as<std::int8_t, short>(in, format, v);
    case Type::uint8: return read_as<std::uint8_t, unsigned short>(in, format, v);
    case Type::int16: return read_as<std::int16_t>(in, format, v);
    case Type::uint16: return read_as<std::uint16_t>(in, format, v);
    case Type::int32: return read_as<std::int32_t>(in, format, v);
    case Type::uint32: return read_as<std::uint32_t>(in, format, v);
    case Type::float32: return read_as<float>(in, format, v);
    case Type::float64: return read_as<double>(in, format, v);
  }
  return false;
}

bool is_float(Type t) { return t == Type::float32 || t == Type::float64; }

}  // namespace

void check_ply(const std::string& path, unsigned long long size, const std::string& where) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(where + ": cannot open file");
  std::string line;
  int format = 0;
  std::vector<Element> elements;
  bool ended = false;
  for (int number = 1; !ended && std::getline(in, line); ++number) {
    std::istringstream ls(line);
    if (number == 1) {
      std::string signature;
      if (!(ls >> signature) || signature != "ply") return;  // CGAL refuses it
      continue;
    }
    if (number == 2) {
      std::string tag, name, version;
      if (!(ls >> tag >> name >> version)) return;
      if (name == "ascii") format = 0;
      else if (name == "binary_little_endian") format = 1;
      else if (name == "binary_big_endian") format = 2;
      else return;  // CGAL refuses it
      continue;
    }
    const std::string at = where + ": PLY header line " + std::to_string(number);
    std::string key;
    if (!(ls >> key)) return;  // CGAL refuses an empty header line
    if (key == "end_header") {
      ended = true;
    } else if (key == "element") {
      std::string name, count;
      ls >> name >> count;
      if (count.empty() || count.find_first_not_of("0123456789") != std::string::npos ||
          count.size() > 19)
        throw InputError(at + ": element '" + name + "' has count '" + count +
                         "' (expected a non-negative integer)");
      const unsigned long long n = std::stoull(count);
      if (n > size)
        throw InputError(at + ": header announces " + std::to_string(n) + " '" + name +
                         "' elements, more than the file's " + std::to_string(size) +
                         " bytes can hold");
      if (name == "halfedge")
        throw InputError(at + ": 'halfedge' elements are not supported (faces only)");
      elements.push_back({name, n, {}});
    } else if (key == "property") {
      if (elements.empty()) throw InputError(at + ": property before any element");
      std::string type, name;
      if (!(ls >> type >> name)) return;  // CGAL refuses it
      Property p;
      if (type == "list") {
        std::string item;
        p.list = true;
        if (!(ls >> item >> p.name)) return;
        if (!parse_type(name, p.count) || is_float(p.count))
          throw InputError(at + ": list count type '" + name +
                           "' (expected char, uchar, short, ushort, int or uint)");
        type = item;
      } else {
        p.name = name;
      }
      if (!parse_type(type, p.type))
        throw InputError(at + ": property '" + p.name + "' has unknown type '" + type + "'");
      elements.back().properties.push_back(p);
    }
  }
  if (!ended) throw InputError(where + ": PLY header has no end_header");
  for (const Element& e : elements) {
    if (e.name != "vertex" && e.name != "vertices") continue;
    for (const char* axis : {"x", "y", "z"}) {
      bool found = false;
      for (const Property& p : e.properties)
        if (p.name == axis) {
          if (p.list || !is_float(p.type))
            throw InputError(where + ": PLY vertex property '" + axis +
                             "' must be float or double");
          found = true;
        }
      if (!found) throw InputError(where + ": PLY vertex element has no '" + axis + "'");
    }
  }
  // Walk the body as CGAL will. A failed read is refused here: CGAL ignores the failure of a
  // face element and reads the next elements' list counts from the failed stream (garbage).
  for (const Element& e : elements)
    for (unsigned long long i = 0; i < e.items; ++i)
      for (const Property& p : e.properties) {
        const auto fail = [&] {
          throw InputError(where + ": PLY " + e.name + " " + std::to_string(i) + " of " +
                           std::to_string(e.items) + ": property '" + p.name +
                           "' is missing or malformed (" +
                           (format == 0 ? "ASCII" : "binary") + " body)");
        };
        double v = 0;
        if (!p.list) {
          if (!read_value(in, format, p.type, v)) fail();
          continue;
        }
        if (!read_value(in, format, p.count, v)) fail();
        const auto pos = in.tellg();
        const double left = pos < 0 ? 0.0 : static_cast<double>(size - static_cast<unsigned long long>(pos));
        const double room = format == 0 ? left / 2 + 1 : left / static_cast<double>(bytes(p.type));
        if (v < 0 || v > room)
          throw InputError(where + ": PLY " + e.name + " " + std::to_string(i) + " list '" +
                           p.name + "' announces " + std::to_string(v) +
                           " items, more than the rest of the file holds");
        for (auto k = static_cast<unsigned long long>(v); k > 0; --k)
          if (!read_value(in, format, p.type, v)) fail();
      }
}

}  // namespace mssfem::mesh::detail
