#include "mssfem/mesh/problem.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mesh {
namespace {

std::string vec_str(const Eigen::Vector3d& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

}  // namespace

BoundarySet face_set(const HexMesh& mesh, std::vector<BrickFace> faces) {
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  BoundarySet s;
  for (const BrickFace& f : faces)
    for (int c : face_corners(f.face)) s.nodes.push_back(mesh.bricks(f.brick, c));
  std::sort(s.nodes.begin(), s.nodes.end());
  s.nodes.erase(std::unique(s.nodes.begin(), s.nodes.end()), s.nodes.end());
  s.faces = std::move(faces);
  return s;
}

BoundarySet faces_on_plane(const HexMesh& mesh, int axis, double value, double tol) {
  if (axis < 0 || axis > 2) throw InputError("plane axis " + std::to_string(axis) + " (must be 0, 1 or 2)");
  std::vector<BrickFace> faces;
  const bool box = is_box_mesh(mesh);
  for (const auto& f : boundary_faces(mesh)) {
    if (box) {
      if (f.axis() != axis) continue;
      const double c = face_centroid(mesh, f)[axis];
      if (std::abs(c - value) <= tol * mesh.sizes(f.brick, axis)) faces.push_back(f);
      continue;
    }
    // General bricks: all four corners on the plane, within tol of the brick's longest edge
    // from corner 0.
    const Eigen::Matrix<double, 8, 3> X = brick_nodes(mesh, f.brick);
    double h = 0;
    for (int a = 1; a < 8; ++a) h = std::max(h, (X.row(a) - X.row(0)).norm());
    bool on = true;
    for (int c : face_corners(f.face)) on = on && std::abs(X(c, axis) - value) <= tol * h;
    if (on) faces.push_back(f);
  }
  return face_set(mesh, std::move(faces));
}

BoundarySet faces_where(const HexMesh& mesh,
                        const std::function<bool(const Eigen::Vector3d&)>& pred) {
  std::vector<BrickFace> faces;
  for (const auto& f : boundary_faces(mesh))
    if (pred(face_centroid(mesh, f))) faces.push_back(f);
  return face_set(mesh, std::move(faces));
}

BoundarySet nodes_where(const HexMesh& mesh,
                        const std::function<bool(const Eigen::Vector3d&)>& pred) {
  BoundarySet s;
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (pred(mesh.nodes.row(i).transpose())) s.nodes.push_back(i);
  return s;
}

const BoundarySet& Problem::set(const std::string& name) const {
  const auto it = sets.find(name);
  if (it == sets.end()) {
    std::string known;
    for (const auto& [n, s] : sets) known += (known.empty() ? "" : ", ") + n;
    throw InputError("boundary set '" + name + "' is not defined (defined: " +
                     (known.empty() ? "none" : known) + ")");
  }
  return it->second;
}

void validate(const Problem& p) {
  validate(p.mesh);
  validate(p.material);
  const auto non_empty = [&](const std::string& name, const std::string& use) -> const BoundarySet& {
    const BoundarySet& s = p.set(name);
    if (s.nodes.empty()) throw InputError(use + " on boundary set '" + name + "', which selects no node");
    return s;
  };
  for (const auto& d : p.dirichlet) {
    non_empty(d.set, "Dirichlet condition");
    if (!d.value.allFinite()) throw InputError("Dirichlet condition on '" + d.set + "': non-finite value");
  }
  for (const auto& t : p.tractions) {
    const BoundarySet& s = non_empty(t.set, "surface traction");
    if (s.faces.empty())
      throw InputError("surface traction on '" + t.set + "': the set has nodes but no faces");
    if (!t.traction.allFinite()) throw InputError("surface traction on '" + t.set + "': non-finite value");
  }
  for (const auto& l : p.point_loads) {
    non_empty(l.set, "point load");
    if (!l.force.allFinite()) throw InputError("point load on '" + l.set + "': non-finite force");
  }
  if (p.gravity) {
    if (!p.gravity->allFinite()) throw InputError("gravity: non-finite value");
    if (!(p.material.rho > 0.0))
      throw InputError("gravity " + vec_str(*p.gravity) + " m/s^2 needs a density rho > 0 (got " +
                       std::to_string(p.material.rho) + ")");
  }
  for (const auto& [name, s] : p.sets)
    for (int n : s.nodes)
      if (n < 0 || n >= p.mesh.num_nodes())
        throw InputError("boundary set '" + name + "' refers to node " + std::to_string(n) +
                         " (mesh has " + std::to_string(p.mesh.num_nodes()) + ")");
  const LoadScale scale = load_scale(p);
  if ((scale.force > 0 || scale.displacement > 0) && !(scale.strain >= kMinLoadStrain)) {
    std::ostringstream m;
    m << "loads: strain scale " << scale.strain << " (max of |F| / (E L^2) with |F| = "
      << scale.force << " N, E = " << p.material.E << " Pa, L = " << scale.length
      << " m, and of max |u_D| / L with max |u_D| = " << scale.displacement
      << " m) is below " << kMinLoadStrain
      << ": positions x = X + u do not resolve such displacements in double precision (the "
         "mass-spring models solve for positions). The response is linear there: scale the "
         "loads up or E down, and the displacements by the same factor";
    throw InputError(m.str());
  }
}

LoadScale load_scale(const Problem& p) {
  LoadScale s;
  if (p.mesh.num_nodes() == 0) return s;
  s.length = (p.mesh.nodes.colwise().maxCoeff() - p.mesh.nodes.colwise().minCoeff()).maxCoeff();
  const Eigen::MatrixX3d f = consistent_nodal_loads(p);
  for (Eigen::Index n = 0; n < f.rows(); ++n) s.force += f.row(n).norm();
  for (const auto& [dof, v] : dirichlet_dofs(p)) s.displacement = std::max(s.displacement, std::abs(v));
  if (s.length > 0)
    s.strain = std::max(s.force / (p.material.E * s.length * s.length), s.displacement / s.length);
  return s;
}

double set_area(const HexMesh& mesh, const BoundarySet& s) {
  double a = 0.0;
  for (const auto& f : s.faces) a += face_area(mesh, f);
  return a;
}

Eigen::Vector3d traction_for_resultant(const Problem& p, const std::string& name,
                                       const Eigen::Vector3d& resultant) {
  const BoundarySet& s = p.set(name);
  const double area = set_area(p.mesh, s);
  if (!(area > 0.0))
    throw InputError("boundary set '" + name + "' selects no face (zero area): a traction needs faces");
  return resultant / area;
}

Eigen::MatrixX3d consistent_nodal_loads(const Problem& p) {
  Eigen::MatrixX3d f = Eigen::MatrixX3d::Zero(p.mesh.num_nodes(), 3);
  for (const auto& t : p.tractions) {
    for (const auto& face : p.set(t.set).faces) {
      const auto corners = face_corners(face.face);
      if (t.field) {
        const Eigen::Matrix<double, 4, 3> fw = face_field_loads(p.mesh, face, t.field);
        for (int i = 0; i < 4; ++i) f.row(p.mesh.bricks(face.brick, corners[static_cast<size_t>(i)])) += fw.row(i);
        continue;
      }
      const Eigen::Vector4d w = face_load_weights(p.mesh, face);  // int N_a dA
      for (int i = 0; i < 4; ++i)
        f.row(p.mesh.bricks(face.brick, corners[static_cast<size_t>(i)])) += w(i) * t.traction.transpose();
    }
  }
  if (p.gravity) {
    for (int b = 0; b < p.mesh.num_bricks(); ++b) {
      const Eigen::Matrix<double, 8, 1> w = brick_load_weights(p.mesh, b);  // int N_a dV
      for (int a = 0; a < 8; ++a) f.row(p.mesh.bricks(b, a)) += p.material.rho * w(a) * p.gravity->transpose();
    }
  }
  if (p.body_force)
    for (int b = 0; b < p.mesh.num_bricks(); ++b) {
      const Eigen::Matrix<double, 8, 3> fb = brick_field_loads(p.mesh, b, p.body_force);
      for (int a = 0; a < 8; ++a) f.row(p.mesh.bricks(b, a)) += fb.row(a);
    }
  for (const auto& l : p.point_loads)
    for (int n : p.set(l.set).nodes) f.row(n) += l.force.transpose();
  if (!f.allFinite()) throw InputError("nodal loads: a traction or body-force field is not finite");
  return f;
}

std::map<int, double> dirichlet_dofs(const Problem& p) {
  std::map<int, double> dofs;
  for (const auto& d : p.dirichlet)
    for (int n : p.set(d.set).nodes) {
      const Eigen::Vector3d v = d.field ? d.field(p.mesh.nodes.row(n).transpose()) : d.value;
      if (!v.allFinite())
        throw InputError("Dirichlet condition on '" + d.set + "': non-finite value at node " +
                         std::to_string(n));
      for (int c = 0; c < 3; ++c)
        if (d.components[static_cast<size_t>(c)]) dofs[3 * n + c] = v[c];
    }
  return dofs;
}

}  // namespace mssfem::mesh
