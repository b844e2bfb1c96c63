// Hexahedral meshes from .vtu, .vtk and .msh files: round trips of box grids with tagged
// boundary quads, and one refusal per kind of bad mesh.
#include <gmsh.h>
#include <gtest/gtest.h>
#include <vtkCellData.h>
#include <vtkCellType.h>
#include <vtkFieldData.h>
#include <vtkIntArray.h>
#include <vtkNew.h>
#include <vtkPoints.h>
#include <vtkStringArray.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "mesh_files.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mapped_block.hpp"
#include "mssfem/mesh/mesh_import.hpp"

using namespace mssfem::mesh;
using mssfem::InputError;
using test::TaggedFace;

namespace {

std::string dir() {
  const auto d = std::filesystem::temp_directory_path() / "mssfem_mesh_import_test";
  std::filesystem::create_directories(d);
  return d.string();
}

/// One VTK cell: its type and point ids (in VTK order), and its "set" value.
struct Cell {
  int type;
  std::vector<vtkIdType> ids;
  int set = 0;
};

/// A .vtu of these points and cells; "set" cell data unless `with_set` is false, and a
/// "set_names" field-data array when `names` is not empty.
void write_cells(const std::string& path, const Eigen::MatrixX3d& x, const std::vector<Cell>& cells,
                 const std::vector<std::string>& names = {}, bool with_set = true) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  for (Eigen::Index i = 0; i < x.rows(); ++i) pts->InsertNextPoint(x(i, 0), x(i, 1), x(i, 2));
  vtkNew<vtkUnstructuredGrid> g;
  g->SetPoints(pts);
  vtkNew<vtkIntArray> set;
  set->SetName("set");
  for (const Cell& c : cells) {
    g->InsertNextCell(c.type, static_cast<vtkIdType>(c.ids.size()), c.ids.data());
    set->InsertNextValue(c.set);
  }
  if (with_set) g->GetCellData()->AddArray(set);
  if (!names.empty()) {
    vtkNew<vtkStringArray> a;
    a->SetName("set_names");
    for (const auto& n : names) a->InsertNextValue(n);
    g->GetFieldData()->AddArray(a);
  }
  vtkNew<vtkXMLUnstructuredGridWriter> w;
  w->SetFileName(path.c_str());
  w->SetInputData(g);
  ASSERT_EQ(w->Write(), 1);
}

std::vector<Cell> mesh_cells(const HexMesh& m, const std::vector<TaggedFace>& quads) {
  std::vector<Cell> cells;
  for (int b = 0; b < m.num_bricks(); ++b) {
    Cell c{VTK_HEXAHEDRON, {}, -1};
    for (int v : test::hex_vertices(m, b)) c.ids.push_back(v);
    cells.push_back(c);
  }
  for (const auto& q : quads) {
    Cell c{VTK_QUAD, {}, q.id};
    for (int v : test::quad_vertices(m, q.face)) c.ids.push_back(v);
    cells.push_back(c);
  }
  return cells;
}

HexMesh box() {
  return build_hex_mesh(box_grid({0, 0, 0}, {0.4, 0.1, 0.2}, {4, 2, 3}));
}

/// The box's end faces x = 0 (id 1) and x = 0.4 (id 2) and its top z = 0.2 (id 5).
std::vector<TaggedFace> end_faces(const HexMesh& m) {
  std::vector<TaggedFace> q = test::tagged(faces_on_plane(m, 0, 0.0), 1);
  for (const auto& f : test::tagged(faces_on_plane(m, 0, 0.4), 2)) q.push_back(f);
  for (const auto& f : test::tagged(faces_on_plane(m, 2, 0.2), 5)) q.push_back(f);
  return q;
}

void expect_same_set(const BoundarySet& a, const BoundarySet& b, const std::string& name) {
  EXPECT_TRUE(a.faces == b.faces) << name;
  EXPECT_EQ(a.nodes, b.nodes) << name;
  EXPECT_FALSE(a.faces.empty()) << name;
}

/// Same nodes (to 1e-15), same bricks, same box sizes, and the sets named as given.
void expect_box_read_back(const ImportedMesh& r, const HexMesh& m,
                          const std::map<std::string, BoundarySet>& sets) {
  ASSERT_EQ(r.mesh.num_nodes(), m.num_nodes());
  EXPECT_LE((r.mesh.nodes - m.nodes).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(r.mesh.bricks, m.bricks);
  ASSERT_TRUE(is_box_mesh(r.mesh));
  EXPECT_LE((r.mesh.sizes - m.sizes).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(r.mesh.ijk.rows(), 0);
  ASSERT_EQ(r.sets.size(), sets.size());
  for (const auto& [name, s] : sets) {
    ASSERT_EQ(r.sets.count(name), 1u) << name;
    expect_same_set(r.sets.at(name), s, name);
  }
}

/// read_hex_mesh(path) throws InputError whose message contains the path and every needle.
void expect_refused(const std::string& path, const std::vector<std::string>& needles) {
  try {
    (void)read_hex_mesh(path);
    ADD_FAILURE() << path << ": accepted";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    for (const auto& n : needles)
      EXPECT_NE(what.find(n), std::string::npos) << n << " in: " << what;
  }
}

/// A single unit hexahedron's 8 points (VTK order) plus `extra` points.
Eigen::MatrixX3d unit_points(int extra = 0) {
  Eigen::MatrixX3d x(8 + extra, 3);
  x.topRows(8) << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 1, 1, 1, 0, 1, 1;
  for (int i = 0; i < extra; ++i) x.row(8 + i) << 2 + i, 0, 0;
  return x;
}
const Cell kUnitHex{VTK_HEXAHEDRON, {0, 1, 2, 3, 4, 5, 6, 7}, 0};

}  // namespace

TEST(MeshImport, VtuBoxWithNamedSets) {
  const HexMesh m = box();
  const std::string path = dir() + "/box.vtu";
  auto cells = mesh_cells(m, end_faces(m));
  cells.push_back({VTK_VERTEX, {0}, 0});  // ignored
  cells.push_back({VTK_LINE, {0, 1}, 0});
  write_cells(path, m.nodes, cells, {"", "clamped", "loaded"});
  expect_box_read_back(read_hex_mesh(path), m,
                       {{"clamped", faces_on_plane(m, 0, 0.0)},
                        {"loaded", faces_on_plane(m, 0, 0.4)},
                        {"5", faces_on_plane(m, 2, 0.2)}});  // past the names: the id as text
}

TEST(MeshImport, LegacyVtkBox) {
  const HexMesh m = box();
  const std::string path = dir() + "/box.vtk";
  test::write_legacy_vtk(path, m, end_faces(m));
  expect_box_read_back(read_hex_mesh(path), m,
                       {{"1", faces_on_plane(m, 0, 0.0)},
                        {"2", faces_on_plane(m, 0, 0.4)},
                        {"5", faces_on_plane(m, 2, 0.2)}});
}

TEST(MeshImport, GmshBoxInMsh22AndMsh41) {
  const HexMesh m = box();
  const std::string path = dir() + "/box.msh";
  test::write_msh22(path, m, end_faces(m), {{1, "clamped"}, {2, "loaded"}});
  const std::map<std::string, BoundarySet> sets = {{"clamped", faces_on_plane(m, 0, 0.0)},
                                                   {"loaded", faces_on_plane(m, 0, 0.4)},
                                                   {"5", faces_on_plane(m, 2, 0.2)}};
  expect_box_read_back(read_hex_mesh(path), m, sets);
  // The same mesh written by Gmsh itself in its current format.
  const std::string path41 = dir() + "/box41.msh";
  gmsh::initialize(0, nullptr, false);
  gmsh::option::setNumber("General.Terminal", 0);
  gmsh::open(path);
  gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
  gmsh::write(path41);
  gmsh::finalize();
  expect_box_read_back(read_hex_mesh(path41), m, sets);
}

TEST(MeshImport, GeneralBricksCarryNoSizes) {
  BlockCorners X;
  X << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1.2, 0, 0.3, 0, 1, 1.3, 0, 1, 0.3, 1, 1, 1.3, 1.2, 1.1;
  const HexMesh m = mapped_block(X, {2, 2, 2});
  const std::string path = dir() + "/skew.vtu";
  write_cells(path, m.nodes, mesh_cells(m, {}));
  const ImportedMesh r = read_hex_mesh(path);
  EXPECT_EQ(r.mesh.bricks, m.bricks);
  EXPECT_LE((r.mesh.nodes - m.nodes).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_FALSE(is_box_mesh(r.mesh));
  EXPECT_EQ(r.mesh.sizes.rows(), 0);
  EXPECT_TRUE(r.sets.empty());
}

TEST(MeshImport, RefusesMissingUnknownAndUnreadableFiles) {
  expect_refused(dir() + "/missing.vtu", {"no such file"});
  const std::string txt = dir() + "/mesh.txt";
  std::ofstream(txt) << "0\n";
  expect_refused(txt, {"unknown extension '.txt'"});
  const std::pair<const char*, const char*> garbage[] = {
      {"/garbage.vtu", "not a VTK XML unstructured grid"},
      {"/garbage.vtk", "not a legacy VTK unstructured grid"},
      {"/garbage.msh", "unreadable (Gmsh: "}};
  for (const auto& [name, needle] : garbage) {
    std::ofstream(dir() + name) << "not a mesh\n";
    expect_refused(dir() + name, {needle});
  }
  // A VTK XML file cut short.
  const HexMesh m = box();
  write_cells(dir() + "/cut.vtu", m.nodes, mesh_cells(m, {}));
  std::filesystem::resize_file(dir() + "/cut.vtu", 600);
  expect_refused(dir() + "/cut.vtu", {});
}

TEST(MeshImport, RefusesNoHexahedron) {
  const std::string path = dir() + "/nohex.vtu";
  write_cells(path, unit_points(), {{VTK_VERTEX, {0}, 0}});
  expect_refused(path, {"no hexahedron"});
}

TEST(MeshImport, RefusesNonFiniteCoordinates) {
  Eigen::MatrixX3d x = unit_points();
  x(6, 2) = std::numeric_limits<double>::quiet_NaN();
  const std::string path = dir() + "/nan.vtu";
  write_cells(path, x, {kUnitHex});
  expect_refused(path, {"node 6 has non-finite", "cell 0 (hexahedron)"});
}

TEST(MeshImport, RefusesInvertedAndDegenerateHexahedra) {
  const std::string inverted = dir() + "/inverted.vtu";
  // Cell 1 has its top and bottom faces swapped: det J < 0 everywhere.
  Eigen::MatrixX3d x(12, 3);
  x.topRows(8) = unit_points();
  x.bottomRows(4) << 0, 0, 2, 1, 0, 2, 1, 1, 2, 0, 1, 2;
  write_cells(inverted, x, {kUnitHex, {VTK_HEXAHEDRON, {8, 9, 10, 11, 4, 5, 6, 7}, 0}});
  expect_refused(inverted, {"cell 1 (hexahedron)", "det J", "inverted or degenerate"});
  const std::string flat = dir() + "/flat.vtu";
  Eigen::MatrixX3d y = unit_points();
  y.col(2).setZero();  // the top face on the bottom one
  write_cells(flat, y, {kUnitHex});
  expect_refused(flat, {"cell 0 (hexahedron)", "det J"});
}

TEST(MeshImport, RefusesNodeOutOfRange) {
  const std::string path = dir() + "/range.vtk";
  std::ofstream(path) << "# vtk DataFile Version 3.0\nm\nASCII\nDATASET UNSTRUCTURED_GRID\n"
                         "POINTS 8 double\n0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1\n"
                         "CELLS 1 9\n8 0 1 2 3 4 5 6 99\nCELL_TYPES 1\n12\n";
  expect_refused(path, {"cell 0 (hexahedron) refers to node 99", "0..7"});
}

TEST(MeshImport, RefusesDanglingNodes) {
  const std::string path = dir() + "/dangling.vtu";
  write_cells(path, unit_points(1), {kUnitHex});
  expect_refused(path, {"node 8 belongs to no hexahedron"});
}

TEST(MeshImport, RefusesQuadThatIsNoBoundaryFace) {
  const HexMesh m = build_hex_mesh(box_grid({0, 0, 0}, {2, 1, 1}, {2, 1, 1}));
  const std::string path = dir() + "/interior.vtu";
  std::vector<Cell> cells = mesh_cells(m, test::tagged(faces_on_plane(m, 0, 0.0), 1));
  // The face x = 1 between the two bricks.
  Cell interior{VTK_QUAD, {}, 3};
  for (int v : test::quad_vertices(m, {0, 1})) interior.ids.push_back(v);
  cells.push_back(interior);
  write_cells(path, m.nodes, cells);
  expect_refused(path, {"cell 3 (quad) of set '3'", "not a boundary face"});
  // The same in a .msh: named by its element tag.
  const std::string msh = dir() + "/interior.msh";
  test::write_msh22(msh, m, {{{0, 1}, 7}}, {});
  expect_refused(msh, {"element 4 (quad) of set '7'", "not a boundary face"});
}

TEST(MeshImport, RefusesOtherCellTypes) {
  Eigen::MatrixX3d x(20, 3);
  x.setRandom();
  x.topRows(8) = unit_points();
  const std::vector<std::pair<Cell, std::string>> cases = {
      {{VTK_TETRA, {0, 1, 2, 4}, 0}, "cell 1 is a vtkTetra (VTK type 10)"},
      {{VTK_WEDGE, {0, 1, 2, 4, 5, 6}, 0}, "cell 1 is a vtkWedge (VTK type 13)"},
      {{VTK_TRIANGLE, {0, 1, 2}, 0}, "(VTK type 5)"},
      {{VTK_QUADRATIC_HEXAHEDRON,
        {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19},
        0},
       "cell 1 is a vtkQuadraticHexahedron (VTK type 25)"},
  };
  for (const auto& [cell, needle] : cases) {
    const std::string path = dir() + "/other.vtu";
    write_cells(path, x, {kUnitHex, cell});
    expect_refused(path, {needle});
  }
  // Gmsh: a tetrahedron (type 4) beside the hexahedron.
  const std::string msh = dir() + "/tet.msh";
  std::ofstream(msh)
      << "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n8\n1 0 0 0\n2 1 0 0\n"
         "3 1 1 0\n4 0 1 0\n5 0 0 1\n6 1 0 1\n7 1 1 1\n8 0 1 1\n$EndNodes\n"
         "$Elements\n2\n1 5 2 1 1 1 2 3 4 5 6 7 8\n2 4 2 1 1 1 2 3 5\n$EndElements\n";
  expect_refused(msh, {"element 2 is a Tetrahedron", "(Gmsh type 4)"});
}

TEST(MeshImport, RefusesQuadWithoutSetId) {
  const HexMesh m = build_hex_mesh(box_grid({0, 0, 0}, {1, 1, 1}, {1, 1, 1}));
  const std::string path = dir() + "/noset.vtu";
  write_cells(path, m.nodes, mesh_cells(m, test::tagged(faces_on_plane(m, 0, 0.0), 1)), {},
              /*with_set=*/false);
  expect_refused(path, {"cell 1 is a quad", "'set', 'boundary_id' or 'gmsh:physical'"});
}
