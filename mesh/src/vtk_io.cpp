#include "mssfem/mesh/vtk_io.hpp"

#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include <filesystem>
#include <ostream>

#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "vtk_write.hpp"

namespace mssfem::mesh {
namespace {

Fields from_vtk(vtkDataSetAttributes* data) {
  Fields f;
  for (int i = 0; i < data->GetNumberOfArrays(); ++i) {
    vtkDataArray* a = data->GetArray(i);
    if (!a || !a->GetName()) continue;
    Eigen::MatrixXd m(a->GetNumberOfTuples(), a->GetNumberOfComponents());
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) m(r, c) = a->GetComponent(r, static_cast<int>(c));
    f[a->GetName()] = std::move(m);
  }
  return f;
}

}  // namespace

void write_vtu(const std::string& path, const HexMesh& mesh, const Fields& point_fields,
               const Fields& cell_fields, const Eigen::MatrixX3d* positions) {
  const Eigen::MatrixX3d& x = positions ? *positions : mesh.nodes;
  if (x.rows() != mesh.nodes.rows()) throw InputError("write_vtu '" + path + "': positions do not match the mesh");
  vtkNew<vtkUnstructuredGrid> grid;
  grid->SetPoints(detail::to_vtk_points(x));
  grid->Allocate(mesh.num_bricks());
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    vtkIdType ids[8];
    for (int k = 0; k < 8; ++k) ids[k] = mesh.bricks(b, kVtkHexCorner[static_cast<size_t>(k)]);
    grid->InsertNextCell(VTK_HEXAHEDRON, 8, ids);
  }
  for (const auto& [name, m] : point_fields) {
    if (m.rows() != mesh.num_nodes())
      throw InputError("write_vtu '" + path + "': point field '" + name + "' has " +
                       std::to_string(m.rows()) + " rows for " + std::to_string(mesh.num_nodes()) + " nodes");
    grid->GetPointData()->AddArray(detail::to_vtk(name, m));
  }
  for (const auto& [name, m] : cell_fields) {
    if (m.rows() != mesh.num_bricks())
      throw InputError("write_vtu '" + path + "': cell field '" + name + "' has " +
                       std::to_string(m.rows()) + " rows for " + std::to_string(mesh.num_bricks()) + " bricks");
    grid->GetCellData()->AddArray(detail::to_vtk(name, m));
  }
  detail::write_vtk_xml<vtkXMLUnstructuredGridWriter>(path, grid.GetPointer());
}

VtuData read_vtu(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw InputError("vtu '" + path + "': no such file");
  vtkNew<vtkXMLUnstructuredGridReader> r;
  r->SetFileName(path.c_str());
  r->Update();
  vtkUnstructuredGrid* g = r->GetOutput();
  if (!g || g->GetNumberOfPoints() == 0) throw InputError("vtu '" + path + "': unreadable or empty");
  VtuData d;
  d.points.resize(g->GetNumberOfPoints(), 3);
  for (vtkIdType i = 0; i < g->GetNumberOfPoints(); ++i) {
    double p[3];
    g->GetPoint(i, p);
    d.points.row(i) << p[0], p[1], p[2];
  }
  d.cells.resize(g->GetNumberOfCells(), 8);
  vtkNew<vtkIdList> ids;
  for (vtkIdType c = 0; c < g->GetNumberOfCells(); ++c) {
    g->GetCellPoints(c, ids);
    if (ids->GetNumberOfIds() != 8) throw InputError("vtu '" + path + "': cell " + std::to_string(c) + " is not a hexahedron");
    for (int k = 0; k < 8; ++k)
      d.cells(c, kVtkHexCorner[static_cast<size_t>(k)]) = static_cast<int>(ids->GetId(k));
  }
  d.point_fields = from_vtk(g->GetPointData());
  d.cell_fields = from_vtk(g->GetCellData());
  return d;
}

void write_pvd(const std::string& path, const std::vector<std::pair<double, std::string>>& steps) {
  write_atomically(path, [&](std::ostream& out) {
    out.precision(17);
    out << "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n";
    for (const auto& [t, file] : steps)
      out << "  <DataSet timestep=\"" << t << "\" group=\"\" part=\"0\" file=\"" << file << "\"/>\n";
    out << "</Collection>\n</VTKFile>\n";
  });
}

}  // namespace mssfem::mesh
