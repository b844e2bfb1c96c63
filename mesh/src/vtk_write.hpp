#pragma once
// What the VTK XML writers of vtk_io.cpp (.vtu) and skin.cpp (.vtp) share: points and field
// arrays in VTK's form, and the atomic appended-binary write.
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkNew.h>
#include <vtkPoints.h>

#include <Eigen/Core>
#include <stdexcept>
#include <string>

#include "mssfem/mesh/atomic_file.hpp"

namespace mssfem::mesh::detail {

/// #P by 3 positions (metres) as double-precision VTK points.
inline vtkNew<vtkPoints> to_vtk_points(const Eigen::MatrixX3d& x) {
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(x.rows());
  for (Eigen::Index i = 0; i < x.rows(); ++i) pts->SetPoint(i, x(i, 0), x(i, 1), x(i, 2));
  return pts;
}

/// A field (one row per point or cell, one column per component) as a named VTK array.
inline vtkNew<vtkDoubleArray> to_vtk(const std::string& name, const Eigen::MatrixXd& m) {
  vtkNew<vtkDoubleArray> a;
  a->SetName(name.c_str());
  a->SetNumberOfComponents(static_cast<int>(m.cols()));
  a->SetNumberOfTuples(m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index c = 0; c < m.cols(); ++c) a->SetComponent(i, static_cast<int>(c), m(i, c));
  return a;
}

/// Writes `data` with a VTK XML writer (appended, raw binary) to a temporary file renamed to
/// path (write_atomically_to_path). Throws std::runtime_error naming the path and VTK's error.
template <class Writer, class Data>
void write_vtk_xml(const std::string& path, Data* data) {
  write_atomically_to_path(path, [&](const std::string& tmp) {
    vtkNew<Writer> w;
    w->SetFileName(tmp.c_str());
    w->SetInputData(data);
    w->SetDataModeToAppended();
    w->EncodeAppendedDataOff();
    // Write() returns 1 even when the stream failed (a full disk): the error code tells.
    if (w->Write() != 1 || w->GetErrorCode() != vtkErrorCode::NoError)
      throw std::runtime_error("VTK failed to write '" + path +
                               "': " + vtkErrorCode::GetStringFromErrorCode(w->GetErrorCode()));
  });
}

}  // namespace mssfem::mesh::detail
