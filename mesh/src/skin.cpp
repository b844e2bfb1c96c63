// Triangle skin carried by the bricks: binding and trilinear interpolation.
#include "mssfem/mesh/skin.hpp"

#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkErrorCode.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkXMLPolyDataWriter.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "vtk_write.hpp"

namespace mssfem::mesh {
namespace {

/// Distance from p to the axis-aligned box [lo, lo + L].
double box_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& L) {
  const Eigen::Vector3d d = (lo - p).cwiseMax(p - (lo + L)).cwiseMax(0.0);
  return d.norm();
}

}  // namespace

SkinBinding bind_skin(const HexMesh& mesh, const VoxelGrid& grid, const Eigen::MatrixX3d& vertices) {
  if (mesh.num_bricks() == 0) throw InputError("bind_skin: the brick mesh is empty");
  if (mesh.ijk.rows() != mesh.num_bricks())
    throw InputError("bind_skin: the brick mesh has no grid cell indices (not a voxel mesh)");
  const std::array<int, 3> n = grid.n;
  const long long cells = static_cast<long long>(n[0]) * n[1] * n[2];
  std::vector<int> cell_brick(static_cast<size_t>(cells), -1);
  auto cell_index = [&](int i, int j, int k) {
    return static_cast<size_t>(i + static_cast<long long>(n[0]) * (j + static_cast<long long>(n[1]) * k));
  };
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const int i = mesh.ijk(b, 0), j = mesh.ijk(b, 1), k = mesh.ijk(b, 2);
    if (i < 0 || j < 0 || k < 0 || i >= n[0] || j >= n[1] || k >= n[2])
      throw InputError("bind_skin: brick " + std::to_string(b) + " lies outside the grid");
    cell_brick[cell_index(i, j, k)] = b;
  }
  const double hmin = grid.h.minCoeff();
  SkinBinding out;
  const Eigen::Index nv = vertices.rows();
  out.brick.assign(static_cast<size_t>(nv), -1);
  out.local.resize(nv, 3);
  std::vector<double> outside(static_cast<size_t>(nv), 0.0);
#pragma omp parallel for schedule(dynamic, 256)
  for (Eigen::Index v = 0; v < nv; ++v) {
    const Eigen::Vector3d p = vertices.row(v).transpose();
    int c[3];
    for (int d = 0; d < 3; ++d) {
      const double s = (p[d] - grid.origin[d]) / grid.h[d];
      c[d] = std::clamp(static_cast<int>(std::floor(s)), 0, n[static_cast<size_t>(d)] - 1);
    }
    int best = cell_brick[cell_index(c[0], c[1], c[2])];
    double best_dist = 0.0;
    if (best >= 0) {
      best_dist = box_distance(p, mesh.nodes.row(mesh.bricks(best, 0)).transpose(),
                               mesh.sizes.row(best).transpose());
    }
    if (best < 0 || best_dist > 0) {
      // Expanding shells of cells (Chebyshev radius r) around c; a cell of shell r is at least
      // (r - 1) hmin away, so stop once that exceeds the best distance found.
      best_dist = std::numeric_limits<double>::infinity();
      const int rmax = std::max({n[0], n[1], n[2]});
      for (int r = 0; r <= rmax; ++r) {
        if ((r - 1) * hmin > best_dist) break;
        for (int k = std::max(0, c[2] - r); k <= std::min(n[2] - 1, c[2] + r); ++k)
          for (int j = std::max(0, c[1] - r); j <= std::min(n[1] - 1, c[1] + r); ++j)
            for (int i = std::max(0, c[0] - r); i <= std::min(n[0] - 1, c[0] + r); ++i) {
              const int cheb = std::max({std::abs(i - c[0]), std::abs(j - c[1]), std::abs(k - c[2])});
              if (cheb != r) continue;
              const int b = cell_brick[cell_index(i, j, k)];
              if (b < 0) continue;
              const double dist = box_distance(p, mesh.nodes.row(mesh.bricks(b, 0)).transpose(),
                                               mesh.sizes.row(b).transpose());
              if (dist < best_dist || (dist == best_dist && b < best)) {
                best_dist = dist;
                best = b;
              }
            }
      }
    }
    out.brick[static_cast<size_t>(v)] = best;
    outside[static_cast<size_t>(v)] = best_dist;
    const Eigen::Vector3d lo = mesh.nodes.row(mesh.bricks(best, 0)).transpose();
    out.local.row(v) = ((p - lo).cwiseQuotient(mesh.sizes.row(best).transpose())).transpose();
  }
  for (double d : outside) {
    if (d > 0) ++out.extrapolated;
    out.max_outside = std::max(out.max_outside, d);
  }
  return out;
}

Eigen::MatrixX3d skin_positions(const HexMesh& mesh, const SkinBinding& binding,
                                const Eigen::MatrixX3d& nodes) {
  if (nodes.rows() != mesh.num_nodes())
    throw std::invalid_argument("skin_positions: node positions do not match the mesh");
  const Eigen::Index nv = binding.local.rows();
  Eigen::MatrixX3d out(nv, 3);
#pragma omp parallel for schedule(static)
  for (Eigen::Index v = 0; v < nv; ++v) {
    const int b = binding.brick[static_cast<size_t>(v)];
    trilinear::Corners X;
    for (int a = 0; a < 8; ++a) X.row(a) = nodes.row(mesh.bricks(b, a));
    out.row(v) = trilinear::point(X, binding.local.row(v).transpose()).transpose();
  }
  return out;
}

void write_vtp(const std::string& path, const TriangleSurface& surface, const Fields& point_fields,
               const Eigen::MatrixX3d* positions) {
  const Eigen::MatrixX3d& x = positions ? *positions : surface.vertices;
  if (x.rows() != surface.vertices.rows())
    throw InputError("write_vtp '" + path + "': positions do not match the surface");
  vtkNew<vtkCellArray> tris;
  for (Eigen::Index t = 0; t < surface.triangles.rows(); ++t) {
    const vtkIdType ids[3] = {surface.triangles(t, 0), surface.triangles(t, 1), surface.triangles(t, 2)};
    tris->InsertNextCell(3, ids);
  }
  vtkNew<vtkPolyData> poly;
  poly->SetPoints(detail::to_vtk_points(x));
  poly->SetPolys(tris);
  for (const auto& [name, m] : point_fields) {
    if (m.rows() != x.rows())
      throw InputError("write_vtp '" + path + "': point field '" + name + "' has " +
                       std::to_string(m.rows()) + " rows for " + std::to_string(x.rows()) + " vertices");
    poly->GetPointData()->AddArray(detail::to_vtk(name, m));
  }
  detail::write_vtk_xml<vtkXMLPolyDataWriter>(path, poly.GetPointer());
}

}  // namespace mssfem::mesh
