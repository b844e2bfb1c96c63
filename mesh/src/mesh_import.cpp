// Hexahedral meshes from .vtu, .vtk and .msh files (mesh_import.hpp).
#include "mssfem/mesh/mesh_import.hpp"

#include <gmsh.h>
#include <vtkCellData.h>
#include <vtkCellTypes.h>
#include <vtkCommand.h>
#include <vtkDataArray.h>
#include <vtkExecutive.h>
#include <vtkFieldData.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkSmartPointer.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridReader.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <numeric>
#include <sstream>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mesh {
namespace {

/// The cells of a file before any check: node references may be out of range.
struct Cells {
  Eigen::MatrixX3d nodes;                       ///< #N by 3, metres
  std::vector<std::array<long long, 8>> hexes;  ///< node indices, corner order a = sx+2sy+4sz
  std::vector<long long> hex_ids;               ///< each hexahedron's cell index / element tag
  std::vector<std::array<long long, 4>> quads;  ///< node indices, any order
  std::vector<long long> quad_ids;              ///< each quad's cell index / element tag
  std::vector<std::string> quad_sets;           ///< each quad's set name; "" for none
  std::string cell_word = "cell";               ///< how the file's cells are named
};

std::string prefix(const std::string& path) {
  return "mesh file '" + path + "': ";
}

/// Checks the cells and builds the mesh and its sets (see read_hex_mesh).
ImportedMesh finish(const Cells& c, const std::string& path) {
  const std::string at = prefix(path);
  const long long n = c.nodes.rows();
  if (c.hexes.empty())
    throw InputError(at + "no hexahedron (VTK_HEXAHEDRON, or Gmsh element type 5) in the file");
  auto cell = [&](long long id, const char* kind) {
    return c.cell_word + " " + std::to_string(id) + " (" + kind + ")";
  };
  auto check_range = [&](long long node, long long id, const char* kind) {
    if (node < 0 || node >= n)
      throw InputError(at + cell(id, kind) + " refers to node " + std::to_string(node) +
                       " (the file has " + std::to_string(n) + " nodes, 0.." +
                       std::to_string(n - 1) + ")");
  };
  std::vector<long long> first_hex(static_cast<size_t>(n), -1);
  for (size_t h = 0; h < c.hexes.size(); ++h)
    for (long long node : c.hexes[h]) {
      check_range(node, c.hex_ids[h], "hexahedron");
      if (first_hex[static_cast<size_t>(node)] < 0)
        first_hex[static_cast<size_t>(node)] = static_cast<long long>(h);
    }
  for (size_t q = 0; q < c.quads.size(); ++q)
    for (long long node : c.quads[q]) check_range(node, c.quad_ids[q], "quad");
  for (long long i = 0; i < n; ++i) {
    const long long h = first_hex[static_cast<size_t>(i)];
    if (!c.nodes.row(i).allFinite()) {
      std::ostringstream msg;
      msg << at << "node " << i << " has non-finite coordinates (" << c.nodes.row(i) << ")";
      if (h >= 0) msg << ", used by " << cell(c.hex_ids[static_cast<size_t>(h)], "hexahedron");
      throw InputError(msg.str());
    }
    if (h < 0)
      throw InputError(at + "node " + std::to_string(i) +
                       " belongs to no hexahedron (remove unused nodes)");
  }

  ImportedMesh out;
  HexMesh& m = out.mesh;
  m.nodes = c.nodes;
  m.bricks.resize(static_cast<Eigen::Index>(c.hexes.size()), 8);
  for (size_t h = 0; h < c.hexes.size(); ++h) {
    for (int a = 0; a < 8; ++a)
      m.bricks(static_cast<Eigen::Index>(h), a) =
          static_cast<int>(c.hexes[h][static_cast<size_t>(a)]);
    const std::string defect = trilinear_defect(brick_nodes(m, static_cast<int>(h)));
    if (!defect.empty()) throw InputError(at + cell(c.hex_ids[h], "hexahedron") + " " + defect);
  }
  assign_box_sizes(m);
  try {
    validate(m);
  } catch (const InputError& e) {
    throw InputError(at + e.what());
  }

  std::map<std::array<int, 4>, BrickFace> boundary;
  for (const BrickFace& f : boundary_faces(m)) {
    std::array<int, 4> key;
    const auto corners = face_corners(f.face);
    for (size_t i = 0; i < 4; ++i) key[i] = m.bricks(f.brick, corners[i]);
    std::sort(key.begin(), key.end());
    boundary[key] = f;
  }
  std::map<std::string, std::vector<BrickFace>> faces;
  for (size_t q = 0; q < c.quads.size(); ++q) {
    std::array<int, 4> key;
    for (size_t i = 0; i < 4; ++i) key[i] = static_cast<int>(c.quads[q][i]);
    std::sort(key.begin(), key.end());
    const auto it = boundary.find(key);
    if (it == boundary.end()) {
      std::string nodes;
      for (long long node : c.quads[q]) nodes += (nodes.empty() ? "" : ", ") + std::to_string(node);
      throw InputError(at + cell(c.quad_ids[q], "quad") +
                       (c.quad_sets[q].empty() ? "" : " of set '" + c.quad_sets[q] + "'") +
                       " with nodes " + nodes +
                       " is not a boundary face of the hexahedra (an interior face, or no face)");
    }
    if (!c.quad_sets[q].empty()) faces[c.quad_sets[q]].push_back(it->second);
  }
  for (auto& [name, fs] : faces) out.sets[name] = face_set(m, std::move(fs));
  return out;
}

// ---- VTK ------------------------------------------------------------------------------------

/// Keeps a reader's error messages (instead of VTK printing them).
class ErrorCatcher : public vtkCommand {
 public:
  static ErrorCatcher* New() { return new ErrorCatcher; }
  void Execute(vtkObject*, unsigned long, void* data) override {
    if (data && message.empty()) message = static_cast<const char*>(data);
    failed = true;
  }
  std::string message;
  bool failed = false;
};

/// The set-id array names accepted on VTK_QUAD cells, in order of preference.
constexpr const char* kSetArrays[] = {"set", "boundary_id", "gmsh:physical"};

Cells read_vtk_cells(const std::string& path, bool xml) {
  const std::string at = prefix(path);
  vtkNew<ErrorCatcher> errors;
  vtkSmartPointer<vtkUnstructuredGrid> g;
  if (xml) {
    vtkNew<vtkXMLUnstructuredGridReader> r;
    if (!r->CanReadFile(path.c_str()))
      throw InputError(at +
                       "not a VTK XML unstructured grid (<VTKFile type=\"UnstructuredGrid\">)");
    r->AddObserver(vtkCommand::ErrorEvent, errors);
    r->GetExecutive()->AddObserver(vtkCommand::ErrorEvent, errors);
    r->SetFileName(path.c_str());
    r->Update();
    g = r->GetOutput();
  } else {
    vtkNew<vtkUnstructuredGridReader> r;
    r->AddObserver(vtkCommand::ErrorEvent, errors);
    r->SetFileName(path.c_str());
    if (!r->IsFileUnstructuredGrid())
      throw InputError(at + "not a legacy VTK unstructured grid (DATASET UNSTRUCTURED_GRID)");
    r->Update();
    g = r->GetOutput();
  }
  if (errors->failed || !g || g->GetNumberOfPoints() == 0)
    throw InputError(at + "unreadable or without points" +
                     (errors->message.empty() ? "" : " (VTK: " + errors->message + ")"));
  Cells c;
  c.nodes.resize(g->GetNumberOfPoints(), 3);
  for (vtkIdType i = 0; i < g->GetNumberOfPoints(); ++i) {
    double p[3];
    g->GetPoint(i, p);
    c.nodes.row(i) << p[0], p[1], p[2];
  }
  vtkDataArray* ids = nullptr;
  std::string ids_name;
  for (const char* name : kSetArrays)
    if ((ids = g->GetCellData()->GetArray(name))) {
      ids_name = name;
      break;
    }
  if (ids && ids->GetNumberOfComponents() != 1)
    throw InputError(at + "cell-data array '" + ids_name + "' has " +
                     std::to_string(ids->GetNumberOfComponents()) + " components (must be 1)");
  vtkStringArray* names = nullptr;
  if (vtkFieldData* fd = g->GetFieldData())
    names = vtkStringArray::SafeDownCast(fd->GetAbstractArray("set_names"));
  vtkNew<vtkIdList> pts;
  for (vtkIdType i = 0; i < g->GetNumberOfCells(); ++i) {
    const int type = g->GetCellType(i);
    if (type == VTK_VERTEX || type == VTK_POLY_VERTEX || type == VTK_LINE || type == VTK_POLY_LINE)
      continue;
    if (type != VTK_HEXAHEDRON && type != VTK_QUAD) {
      const char* cls = vtkCellTypes::GetClassNameFromTypeId(type);
      throw InputError(at + "cell " + std::to_string(i) + " is a " + (cls ? cls : "cell") +
                       " (VTK type " + std::to_string(type) +
                       "): only linear hexahedra (VTK_HEXAHEDRON, 12), boundary quads (VTK_QUAD, "
                       "9), vertices and lines are read");
    }
    g->GetCellPoints(i, pts);
    const vtkIdType k = pts->GetNumberOfIds();
    if (k != (type == VTK_HEXAHEDRON ? 8 : 4))
      throw InputError(at + "cell " + std::to_string(i) + " has " + std::to_string(k) +
                       " points for its type " + std::to_string(type));
    if (type == VTK_HEXAHEDRON) {
      std::array<long long, 8> hex;
      for (size_t v = 0; v < 8; ++v)
        hex[static_cast<size_t>(kVtkHexCorner[v])] = pts->GetId(static_cast<vtkIdType>(v));
      c.hexes.push_back(hex);
      c.hex_ids.push_back(i);
      continue;
    }
    if (!ids) {
      std::string arrays;
      for (int a = 0; a < g->GetCellData()->GetNumberOfArrays(); ++a) {
        const char* an = g->GetCellData()->GetArrayName(a);
        arrays += std::string(arrays.empty() ? "" : ", ") + "'" + (an ? an : "") + "'";
      }
      throw InputError(at + "cell " + std::to_string(i) +
                       " is a quad, but the file has no cell-data array 'set', 'boundary_id' or "
                       "'gmsh:physical' with its boundary set's id (cell arrays: " +
                       (arrays.empty() ? "none" : arrays) + ")");
    }
    const double v = ids->GetTuple1(i);
    if (!(std::abs(v) < 9e15) || v != std::floor(v)) {
      std::ostringstream msg;
      msg << at << "cell " << i << " (quad) has set id " << v << " in '" << ids_name
          << "' (must be an integer)";
      throw InputError(msg.str());
    }
    const long long id = std::llround(v);
    std::string name;
    if (names && id >= 0 && id < names->GetNumberOfValues())
      name = names->GetValue(static_cast<vtkIdType>(id));
    if (name.empty()) name = std::to_string(id);
    std::array<long long, 4> quad;
    for (size_t q = 0; q < 4; ++q) quad[q] = pts->GetId(static_cast<vtkIdType>(q));
    c.quads.push_back(quad);
    c.quad_ids.push_back(i);
    c.quad_sets.push_back(name);
  }
  return c;
}

// ---- Gmsh -----------------------------------------------------------------------------------

/// One use of Gmsh's API: initialized silent, always finalized.
struct GmshSession {
  GmshSession() {
    gmsh::initialize(0, nullptr, /*readConfigFiles=*/false);
    gmsh::option::setNumber("General.Terminal", 0);
  }
  ~GmshSession() { gmsh::finalize(); }
  GmshSession(const GmshSession&) = delete;
  GmshSession& operator=(const GmshSession&) = delete;
};

std::mutex gmsh_mutex;

std::string gmsh_error() {
  std::string e;
  try {
    gmsh::logger::getLastError(e);
  } catch (...) {
  }
  return e.empty() ? "no message" : e;
}

Cells read_gmsh_cells(const std::string& path) {
  const std::string at = prefix(path);
  Cells c;
  c.cell_word = "element";
  std::vector<std::size_t> tags;
  std::vector<double> coords, param;
  gmsh::model::mesh::getNodes(tags, coords, param, -1, -1, false, false);
  // Nodes in the order of their tags.
  std::vector<size_t> order(tags.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return tags[a] < tags[b]; });
  std::unordered_map<std::size_t, long long> index;
  c.nodes.resize(static_cast<Eigen::Index>(tags.size()), 3);
  for (size_t i = 0; i < order.size(); ++i) {
    index[tags[order[i]]] = static_cast<long long>(i);
    for (int d = 0; d < 3; ++d)
      c.nodes(static_cast<Eigen::Index>(i), d) = coords[3 * order[i] + static_cast<size_t>(d)];
  }
  auto node = [&](std::size_t element, std::size_t tag) {
    const auto it = index.find(tag);
    if (it == index.end())
      throw InputError(at + "element " + std::to_string(element) + " refers to node tag " +
                       std::to_string(tag) + ", which the file does not define");
    return it->second;
  };
  std::vector<int> types;
  gmsh::model::mesh::getElementTypes(types, -1, -1);
  // getElementsByType fills vectors that are not empty in place (Gmsh 4.8): pass empty ones.
  std::vector<std::size_t> etags, enodes;
  auto elements = [&](int type, int entity) {
    etags.clear();
    enodes.clear();
    gmsh::model::mesh::getElementsByType(type, etags, enodes, entity);
  };
  for (int t : types) {
    if (t == 5 || t == 3 || t == 15 || t == 1) continue;  // hexahedra, quads, points, lines
    elements(t, -1);
    std::string name;
    int dim = 0, order_ = 0, num = 0, primary = 0;
    std::vector<double> local;
    gmsh::model::mesh::getElementProperties(t, name, dim, order_, num, local, primary);
    throw InputError(
        at + "element " + (etags.empty() ? "?" : std::to_string(etags.front())) + " is a " + name +
        " (Gmsh type " + std::to_string(t) +
        "): only linear hexahedra (type 5), quadrangles (3), points and lines are read");
  }
  elements(5, -1);
  for (size_t e = 0; e < etags.size(); ++e) {
    std::array<long long, 8> hex;
    for (size_t v = 0; v < 8; ++v)
      hex[static_cast<size_t>(kVtkHexCorner[v])] = node(etags[e], enodes[8 * e + v]);
    c.hexes.push_back(hex);
    c.hex_ids.push_back(static_cast<long long>(etags[e]));
  }
  // The quads of dimension-2 physical groups go into the group's set; the others are checked only.
  std::unordered_set<std::size_t> grouped;
  auto add_quads = [&](int entity, const std::string& set) {
    elements(3, entity);
    for (size_t e = 0; e < etags.size(); ++e) {
      if (set.empty() && grouped.count(etags[e])) continue;
      if (!set.empty()) grouped.insert(etags[e]);
      std::array<long long, 4> quad;
      for (size_t v = 0; v < 4; ++v) quad[v] = node(etags[e], enodes[4 * e + v]);
      c.quads.push_back(quad);
      c.quad_ids.push_back(static_cast<long long>(etags[e]));
      c.quad_sets.push_back(set);
    }
  };
  gmsh::vectorpair groups;
  gmsh::model::getPhysicalGroups(groups, 2);
  for (const auto& [dim, tag] : groups) {
    std::string name;
    gmsh::model::getPhysicalName(dim, tag, name);
    if (name.empty()) name = std::to_string(tag);
    std::vector<int> entities;
    gmsh::model::getEntitiesForPhysicalGroup(dim, tag, entities);
    for (int entity : entities) add_quads(entity, name);
  }
  add_quads(-1, "");
  return c;
}

Cells read_msh_cells(const std::string& path) {
  const std::lock_guard<std::mutex> lock(gmsh_mutex);
  GmshSession session;
  try {
    gmsh::open(path);
  } catch (...) {
    throw InputError(prefix(path) + "unreadable (Gmsh: " + gmsh_error() + ")");
  }
  try {
    return read_gmsh_cells(path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(prefix(path) + "Gmsh failed: " + e.what());
  } catch (...) {
    throw InputError(prefix(path) + "Gmsh failed: " + gmsh_error());
  }
}

}  // namespace

ImportedMesh read_hex_mesh(const std::string& path) {
  namespace fs = std::filesystem;
  if (!fs::is_regular_file(path))
    throw InputError(prefix(path) + (fs::exists(path) ? "not a regular file" : "no such file"));
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (ext == ".vtu") return finish(read_vtk_cells(path, true), path);
  if (ext == ".vtk") return finish(read_vtk_cells(path, false), path);
  if (ext == ".msh") return finish(read_msh_cells(path), path);
  throw InputError(prefix(path) + "unknown extension '" + ext + "' (read: .vtu, .vtk, .msh)");
}

}  // namespace mssfem::mesh
