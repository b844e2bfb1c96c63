#pragma once
// Linear hexahedral meshes made elsewhere (Gmsh, ParaView, meshio, ...) read into a HexMesh with
// named boundary sets.
//
// Formats, chosen by the file's extension:
//  - .vtu (VTK XML) and .vtk (legacy VTK) unstructured grids. Volume cells: VTK_HEXAHEDRON (12).
//    Boundary sets: VTK_QUAD (9) cells, each carrying the integer id of its set in a cell-data
//    array named "set", "boundary_id" or "gmsh:physical" (the first of these names the file has;
//    its values on the hexahedra are ignored). The set's name is entry `id` (0-based) of a string
//    field-data array "set_names" when the file has one and that entry is not empty, else the id
//    as text ("3"). VTK_VERTEX, VTK_POLY_VERTEX, VTK_LINE and VTK_POLY_LINE cells are ignored.
//  - .msh (Gmsh, any version Gmsh's API reads). Volume elements: hexahedra (Gmsh type 5).
//    Boundary sets: the quadrangles (type 3) of each physical group of dimension 2, named by the
//    group's physical name, else by its tag as text. Points (15) and lines (1) are ignored, and so
//    are physical groups of other dimensions; quadrangles outside any group belong to no set.
// Any other cell (triangles, tetrahedra, wedges, pyramids, second-order cells, ...) is refused.
// Hexahedron vertices are in VTK / Gmsh order (kVtkHexCorner) and converted to a = sx+2sy+4sz.
// Every quad must have the 4 nodes (in any order) of a boundary face of the hexahedra; a set's
// faces are those brick faces and its nodes their corners. Sets of the same name merge.
#include <map>
#include <string>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mesh/problem.hpp"

namespace mssfem::mesh {

/// A mesh read from a file with its named boundary sets.
struct ImportedMesh {
  /// Nodes in file order (Gmsh: by tag; all of them, every node must belong to a hexahedron),
  /// bricks in the order of the file's hexahedra; box sizes when every brick is an axis-aligned box
  /// (assign_box_sizes), else 0 by 3; ijk empty.
  HexMesh mesh;
  std::map<std::string, BoundarySet> sets;  ///< set name -> boundary faces and their nodes
};

/// Reads a .vtu, .vtk or .msh file (see above). Throws InputError naming the file and, for a bad
/// cell, the cell (VTK: its index; Gmsh: its element tag): a missing, unreadable or empty file,
/// an unknown extension, a cell type other than those above, no hexahedron, a node out of range,
/// non-finite coordinates, a node of no hexahedron, an inverted or degenerate hexahedron
/// (trilinear_defect), a quad that is not a boundary face, a quad without a set id. Reading .msh
/// files uses Gmsh's global state: calls are serialized, and must not overlap with other users of
/// Gmsh's API in the same process.
ImportedMesh read_hex_mesh(const std::string& path);

}  // namespace mssfem::mesh
