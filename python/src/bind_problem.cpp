// The Python class mssfem.Problem: the geometries a study can have (box, L-shape, mapped block,
// voxel mask, voxelized surface; imported meshes in module.cpp), the material, named sets and
// loads, uniform or given by Python functions of the rest position.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <sstream>
#include <string>

#include "bindings.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mapped_block.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mesh/surface.hpp"

namespace py = pybind11;

namespace mssfem::python {
namespace {

/// A Python function of the rest position as a mesh::Field. The solvers run with the GIL
/// released and copy problems freely, so the function is held by a shared pointer whose last
/// owner takes the GIL to release it, and every call takes the GIL. A call that raises, or
/// returns anything but 3 finite numbers, throws InputError naming the field and the point.
mesh::Field field_of(const py::function& f, const std::string& what) {
  auto held = std::shared_ptr<py::function>(new py::function(f), [](py::function* p) {
    py::gil_scoped_acquire gil;
    delete p;
  });
  return [held, what](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    py::gil_scoped_acquire gil;
    std::ostringstream at;
    at.precision(17);
    at << "(" << x[0] << ", " << x[1] << ", " << x[2] << ")";
    Eigen::Vector3d v;
    try {
      v = (*held)(x).cast<Eigen::Vector3d>();
    } catch (py::error_already_set& e) {
      const std::string type = py::str(e.type().attr("__name__"));
      const std::string message = py::str(e.value());
      throw InputError(what + " at x = " + at.str() + " raised " + type + ": " + message);
    } catch (const py::cast_error&) {
      throw InputError(what + " at x = " + at.str() + " must return 3 numbers");
    }
    if (!v.allFinite()) throw InputError(what + " at x = " + at.str() + " is not finite");
    return v;
  };
}

/// Evaluates the field once at the first node, so that a wrong function is refused when it is
/// given rather than inside a solve.
mesh::Field checked_field(const mesh::Problem& p, const py::function& f, const std::string& what) {
  mesh::Field field = field_of(f, what);
  if (p.mesh.num_nodes() > 0) (void)field(p.mesh.nodes.row(0).transpose());
  return field;
}

mesh::Problem on(mesh::HexMesh mesh) {
  mesh::Problem p;
  p.mesh = std::move(mesh);
  return p;
}

std::string describe(const mesh::Problem& p) {
  std::ostringstream s;
  s << "Problem(" << p.mesh.num_nodes() << " nodes, " << p.mesh.num_bricks() << " bricks, E "
    << p.material.E << " Pa, nu " << p.material.nu << ", rho " << p.material.rho
    << " kg/m^3, sets [";
  bool first = true;
  for (const auto& [name, set] : p.sets) {
    s << (first ? "" : ", ") << name;
    first = false;
  }
  s << "], " << p.dirichlet.size() << " Dirichlet, " << p.tractions.size() << " tractions, "
    << p.point_loads.size() << " point loads" << (p.gravity ? ", gravity" : "")
    << (p.body_force ? ", body force" : "") << ")";
  return s.str();
}

// The constructors: boxes, L-shapes, mapped blocks, voxel masks, voxelized surfaces.
void bind_constructors(py::class_<mesh::Problem>& c) {
  c.def_static(
       "box",
       [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const std::array<int, 3>& res) {
         return on(mesh::build_hex_mesh(mesh::box_grid(lo, hi, res)));
       },
       py::arg("lo"), py::arg("hi"), py::arg("resolution"),
       "Box [lo, hi] (m) of resolution[0] x [1] x [2] bricks")
      .def_static(
          "l_shape",
          [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double x_notch, double y_notch,
             const std::array<int, 3>& res) {
            return on(mesh::build_hex_mesh(mesh::l_shape_grid(lo, hi, x_notch, y_notch, res)));
          },
          py::arg("lo"), py::arg("hi"), py::arg("x_notch"), py::arg("y_notch"),
          py::arg("resolution"), "Extruded L: the box minus [x_notch, hi.x] x [y_notch, hi.y]")
      .def_static(
          "mapped_block",
          [](const Eigen::Matrix<double, 8, 3>& corners, const std::array<int, 3>& n) {
            mesh::Problem p = on(mesh::mapped_block(corners, n));
            p.sets = mesh::block_faces(p.mesh);
            return p;
          },
          py::arg("corners"), py::arg("resolution"),
          "The block of 8 corner points (8 x 3, m; row a = sx + 2 sy + 4 sz) subdivided by its "
          "trilinear map into resolution[0] x [1] x [2] bricks, with its six faces as the sets "
          "s1=0, s1=1, s2=0, s2=1, s3=0, s3=1")
      .def_static(
          "voxel_mask",
          [](const std::string& path) {
            return on(mesh::build_hex_mesh(mesh::read_voxel_mask(path)));
          },
          py::arg("path"), "Bricks from a voxel-mask file")
      .def_static(
          "voxelized_surface",
          [](const std::string& path, double brick_size) {
            if (!(brick_size > 0) || !std::isfinite(brick_size))
              throw InputError("voxelized_surface: brick_size must be > 0 (m)");
            const mesh::TriangleSurface s = mesh::read_surface(path);
            py::gil_scoped_release release;
            return on(
                mesh::build_hex_mesh(mesh::voxelize(s, Eigen::Vector3d::Constant(brick_size))));
          },
          py::arg("path"), py::arg("brick_size"),
          "Cubic bricks of the given size (m) whose centres are inside a closed .off, .stl, "
          ".obj or .ply surface (generalized winding number)");
}

// The mesh and the material.
void bind_properties(py::class_<mesh::Problem>& c) {
  c.def("__repr__", &describe)
      .def_property_readonly(
          "nodes", [](const mesh::Problem& p) { return p.mesh.nodes; }, "#N x 3 rest positions, m")
      .def_property_readonly(
          "bricks",
          [](const mesh::Problem& p) { return Eigen::MatrixXi(p.mesh.bricks.cast<int>()); },
          "#B x 8 corner node indices, corner a = sx + 2 sy + 4 sz")
      .def_property_readonly("num_nodes", [](const mesh::Problem& p) { return p.mesh.num_nodes(); })
      .def_property_readonly("num_bricks",
                             [](const mesh::Problem& p) { return p.mesh.num_bricks(); })
      .def_property_readonly(
          "material",
          [](const mesh::Problem& p) {
            return py::dict(py::arg("E") = p.material.E, py::arg("nu") = p.material.nu,
                            py::arg("rho") = p.material.rho);
          },
          "dict(E in Pa, nu, rho in kg/m^3)")
      .def(
          "set_material",
          [](mesh::Problem& p, double E, double nu, double rho) {
            const mesh::Material m{E, nu, rho};
            mesh::validate(m);
            p.material = m;
          },
          py::arg("E"), py::arg("nu"), py::arg("rho") = 0.0,
          "Young's modulus (Pa, > 0), Poisson's ratio (-1 < nu < 0.5), density (kg/m^3)");
}

// Named sets.
void bind_sets(py::class_<mesh::Problem>& c) {
  c.def(
       "add_faces_on_plane",
       [](mesh::Problem& p, const std::string& name, int axis, double value) {
         if (axis < 0 || axis > 2) throw InputError("add_faces_on_plane: axis must be 0, 1 or 2");
         mesh::BoundarySet s = mesh::faces_on_plane(p.mesh, axis, value);
         if (s.nodes.empty())
           throw InputError("add_faces_on_plane: no boundary face on plane x[" +
                            std::to_string(axis) + "] = " + std::to_string(value));
         p.sets[name] = std::move(s);
       },
       py::arg("name"), py::arg("axis"), py::arg("value"),
       "A named set: the boundary faces on the plane x[axis] = value")
      .def(
          "add_faces_where",
          [](mesh::Problem& p, const std::string& name,
             const std::function<bool(const Eigen::Vector3d&)>& pred) {
            mesh::BoundarySet s = mesh::faces_where(p.mesh, pred);
            if (s.nodes.empty())
              throw InputError("add_faces_where: no boundary face of set '" + name +
                               "' passes the predicate");
            p.sets[name] = std::move(s);
          },
          py::arg("name"), py::arg("predicate"),
          "A named set: the boundary faces whose rest centroid passes predicate(x)")
      .def(
          "add_nodes_where",
          [](mesh::Problem& p, const std::string& name,
             const std::function<bool(const Eigen::Vector3d&)>& pred) {
            p.sets[name] = mesh::nodes_where(p.mesh, pred);
          },
          py::arg("name"), py::arg("predicate"), "A node-only set: nodes whose position passes")
      .def_property_readonly(
          "sets",
          [](const mesh::Problem& p) {
            std::map<std::string, std::vector<int>> out;
            for (const auto& [n, s] : p.sets) out[n] = s.nodes;
            return out;
          },
          "Set name -> node indices");
}

// Dirichlet conditions, loads and validation.
void bind_conditions(py::class_<mesh::Problem>& c) {
  c.def(
       "fix",
       [](mesh::Problem& p, const std::string& set, const std::array<bool, 3>& components,
          const Eigen::Vector3d& value) {
         p.dirichlet.push_back({set, components, value});
       },
       py::arg("set"), py::arg("components") = std::array<bool, 3>{true, true, true},
       py::arg("value") = Eigen::Vector3d::Zero(),
       "Prescribe the displacement (m) of a set's nodes on the selected components")
      .def(
          "fix_field",
          [](mesh::Problem& p, const std::string& set, const py::function& u,
             const std::array<bool, 3>& components) {
            p.dirichlet.push_back({set, components, Eigen::Vector3d::Zero(),
                                   checked_field(p, u, "fix_field('" + set + "')")});
          },
          py::arg("set"), py::arg("u"),
          py::arg("components") = std::array<bool, 3>{true, true, true},
          "Prescribe the displacement u(x) (m, a function of the rest position) on a set's nodes")
      .def(
          "add_traction",
          [](mesh::Problem& p, const std::string& set, const Eigen::Vector3d& t) {
            p.tractions.push_back({set, t});
          },
          py::arg("set"), py::arg("traction"), "Uniform traction (Pa) on a face set")
      .def(
          "add_traction_field",
          [](mesh::Problem& p, const std::string& set, const py::function& t) {
            p.tractions.push_back({set, Eigen::Vector3d::Zero(),
                                   checked_field(p, t, "add_traction_field('" + set + "')")});
          },
          py::arg("set"), py::arg("traction"),
          "Traction t(x) (Pa, a function of the rest position) on a face set")
      .def(
          "add_traction_resultant",
          [](mesh::Problem& p, const std::string& set, const Eigen::Vector3d& force) {
            p.tractions.push_back({set, mesh::traction_for_resultant(p, set, force)});
          },
          py::arg("set"), py::arg("force"), "Uniform traction with the given resultant (N)")
      .def(
          "add_point_load",
          [](mesh::Problem& p, const std::string& set, const Eigen::Vector3d& f) {
            p.point_loads.push_back({set, f});
          },
          py::arg("set"), py::arg("force"), "Force (N) on every node of a set")
      .def(
          "set_gravity", [](mesh::Problem& p, const Eigen::Vector3d& g) { p.gravity = g; },
          py::arg("g"), "Body force rho g (m/s^2)")
      .def(
          "set_body_force",
          [](mesh::Problem& p, const py::function& b) {
            p.body_force = checked_field(p, b, "set_body_force");
          },
          py::arg("b"), "Body force b(x) (N/m^3, a function of the rest position), added to rho g")
      .def("nodal_loads", &mesh::consistent_nodal_loads, "#N x 3 consistent nodal loads, N")
      .def(
          "validate", [](const mesh::Problem& p) { mesh::validate(p); },
          "Raise ValueError naming the first bad item");
}

}  // namespace

void bind_problem(py::module_& m) {
  py::class_<mesh::Problem> c(m, "Problem", "Mesh, material, named sets and loads (SI units)");
  bind_constructors(c);
  bind_properties(c);
  bind_sets(c);
  bind_conditions(c);
}

}  // namespace mssfem::python
