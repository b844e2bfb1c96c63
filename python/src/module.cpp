// The Python module `mssfem` (its pure-Python part is python/mssfem/__init__.py): problems,
// the model registry, static solves, the converged FEM reference, per-node errors, and the
// command line itself. InputError surfaces as ValueError, SolverError as mssfem.SolverError.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "mssfem/experiments/cli.hpp"
#include "mssfem/experiments/error_metrics.hpp"
#include "mssfem/experiments/model_list.hpp"
#include "mssfem/experiments/results.hpp"
#include "mssfem/experiments/runtime_info.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mesh_import.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/registry.hpp"

namespace py = pybind11;
using namespace mssfem;

namespace {

/// The problem's input checks before any solve (mesh::validate: InputError naming the item).
void check(const mesh::Problem& p) {
  mesh::validate(p);
}

models::ModelSettings settings(const std::string& corrective, const std::string& mc_base) {
  models::ModelSettings s;
  s.rule = mss::parse_corrective_rule(corrective);
  s.mc_base = models::parse_mc_base(mc_base);
  return s;
}

/// A registered model built on a problem (entries with a factory only).
struct Model {
  std::string name;
  std::shared_ptr<mss::ForceModel> model;
};

py::tuple csc(const mss::SparseMatrix& K0) {
  mss::SparseMatrix K = K0;
  K.makeCompressed();
  const Eigen::Index nnz = K.nonZeros();
  Eigen::VectorXd data = Eigen::Map<const Eigen::VectorXd>(K.valuePtr(), nnz);
  Eigen::VectorXi indices = Eigen::Map<const Eigen::VectorXi>(K.innerIndexPtr(), nnz);
  Eigen::VectorXi indptr = Eigen::Map<const Eigen::VectorXi>(K.outerIndexPtr(), K.outerSize() + 1);
  return py::make_tuple(data, indices, indptr, py::make_tuple(K.rows(), K.cols()));
}

py::dict reference(const mesh::Problem& p, double tolerance, long long max_dofs) {
  check(p);
  fem_reference::ConvergenceOptions co;
  co.tolerance = tolerance;
  co.max_dofs = max_dofs;
  const fem_reference::ConvergedReference r =
      fem_reference::converged_reference(p, p.mesh.nodes, co);
  py::list table;
  for (const auto& row : r.table)
    table.append(py::dict(py::arg("degree") = row.degree, py::arg("refinements") = row.refinements,
                          py::arg("dofs") = row.dofs, py::arg("change") = row.change,
                          py::arg("max_abs_u") = row.max_abs_u, py::arg("seconds") = row.seconds,
                          py::arg("solver") = row.solver));
  return py::dict(py::arg("u") = r.solution.u_at_points, py::arg("converged") = r.converged,
                  py::arg("final_change") = r.final_change, py::arg("table") = table);
}

py::dict errors(const mesh::Problem& p, const Eigen::MatrixX3d& u, const Eigen::MatrixX3d& u_ref) {
  if (u.rows() != p.mesh.num_nodes() || u_ref.rows() != p.mesh.num_nodes())
    throw InputError("node_errors: u and u_ref must have one row per node (" +
                     std::to_string(p.mesh.num_nodes()) + ")");
  std::vector<bool> excluded(static_cast<size_t>(p.mesh.num_nodes()), false);
  for (const auto& [dof, v] : mesh::dirichlet_dofs(p))
    excluded[static_cast<size_t>(dof / 3)] = true;
  const experiments::NodeErrors e = experiments::node_errors(u, u_ref, excluded);
  return py::dict(py::arg("err_rel") = e.err_rel, py::arg("err_nrm") = e.err_nrm,
                  py::arg("mean_rel") = e.rel.mean, py::arg("sd_rel") = e.rel.sd,
                  py::arg("max_rel") = e.rel.max, py::arg("mean_nrm") = e.nrm.mean,
                  py::arg("sd_nrm") = e.nrm.sd, py::arg("max_nrm") = e.nrm.max,
                  py::arg("counted") = e.counted);
}

int run_cli(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"mssfem"};
  for (const auto& a : args) argv.push_back(a.c_str());
  py::gil_scoped_release release;
  return experiments::cli_main(static_cast<int>(argv.size()), argv.data());
}

}  // namespace

PYBIND11_MODULE(_mssfem, m) {
  m.doc() = "mssfem: calibrated mass-spring systems checked against deal.II finite elements";
  static py::exception<SolverError> solver_error(m, "SolverError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const SolverError& e) {
      solver_error(e.what());
    }
  });
  // deal.II's MPI (p4est, Trilinos) for the reference; torn down by mssfem._finalize at exit.
  m.def("_initialize_mpi", [] {
    static int argc = 1;
    static char name[] = "mssfem";
    static char* args[] = {name, nullptr};
    static char** argv = args;
    return std::make_shared<fem_reference::MpiSession>(argc, argv);
  });
  py::class_<fem_reference::MpiSession, std::shared_ptr<fem_reference::MpiSession>>(m,
                                                                                    "_MpiSession");

  m.def("commit", &experiments::commit_id, "The git commit the module was built from");
  m.def(
      "models",
      [] {
        py::list out;
        for (const auto& e : experiments::model_registry().entries())
          out.append(py::dict(py::arg("name") = e.name, py::arg("description") = e.description,
                              py::arg("options") = e.options,
                              py::arg("nonlinear") = e.geometrically_nonlinear,
                              py::arg("force_model") = static_cast<bool>(e.make)));
        return out;
      },
      "The registered models, in the studies' order: name, description, options, nonlinear");

  py::class_<mesh::Problem>(m, "Problem", "Mesh, material, named sets and loads (SI units)")
      .def_static(
          "box",
          [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, const std::array<int, 3>& res) {
            mesh::Problem p;
            p.mesh = mesh::build_hex_mesh(mesh::box_grid(lo, hi, res));
            return p;
          },
          py::arg("lo"), py::arg("hi"), py::arg("resolution"),
          "Box [lo, hi] (m) of resolution[0] x [1] x [2] bricks")
      .def_static(
          "l_shape",
          [](const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double x_notch, double y_notch,
             const std::array<int, 3>& res) {
            mesh::Problem p;
            p.mesh = mesh::build_hex_mesh(mesh::l_shape_grid(lo, hi, x_notch, y_notch, res));
            return p;
          },
          py::arg("lo"), py::arg("hi"), py::arg("x_notch"), py::arg("y_notch"),
          py::arg("resolution"), "Extruded L: the box minus [x_notch, hi.x] x [y_notch, hi.y]")
      .def_static(
          "voxel_mask",
          [](const std::string& path) {
            mesh::Problem p;
            p.mesh = mesh::build_hex_mesh(mesh::read_voxel_mask(path));
            return p;
          },
          py::arg("path"), "Bricks from a voxel-mask file")
      .def_property_readonly(
          "nodes", [](const mesh::Problem& p) { return p.mesh.nodes; }, "#N x 3 rest positions, m")
      .def_property_readonly(
          "bricks",
          [](const mesh::Problem& p) { return Eigen::MatrixXi(p.mesh.bricks.cast<int>()); },
          "#B x 8 corner node indices, corner a = sx + 2 sy + 4 sz")
      .def_property_readonly("num_nodes", [](const mesh::Problem& p) { return p.mesh.num_nodes(); })
      .def_property_readonly("num_bricks",
                             [](const mesh::Problem& p) { return p.mesh.num_bricks(); })
      .def(
          "set_material",
          [](mesh::Problem& p, double E, double nu, double rho) {
            p.material = {E, nu, rho};
            mesh::validate(p.material);
          },
          py::arg("E"), py::arg("nu"), py::arg("rho") = 0.0,
          "Young's modulus (Pa, > 0), Poisson's ratio (-1 < nu < 0.5), density (kg/m^3)")
      .def(
          "add_faces_on_plane",
          [](mesh::Problem& p, const std::string& name, int axis, double value) {
            if (axis < 0 || axis > 2)
              throw InputError("add_faces_on_plane: axis must be 0, 1 or 2");
            p.sets[name] = mesh::faces_on_plane(p.mesh, axis, value);
            if (p.sets[name].nodes.empty())
              throw InputError("add_faces_on_plane: no boundary face on plane x[" +
                               std::to_string(axis) + "] = " + std::to_string(value));
          },
          py::arg("name"), py::arg("axis"), py::arg("value"),
          "A named set: the boundary faces on the plane x[axis] = value")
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
          "Set name -> node indices")
      .def(
          "fix",
          [](mesh::Problem& p, const std::string& set, const std::array<bool, 3>& components,
             const Eigen::Vector3d& value) {
            p.dirichlet.push_back({set, components, value});
          },
          py::arg("set"), py::arg("components") = std::array<bool, 3>{true, true, true},
          py::arg("value") = Eigen::Vector3d::Zero(),
          "Prescribe the displacement (m) of a set's nodes on the selected components")
      .def(
          "add_traction",
          [](mesh::Problem& p, const std::string& set, const Eigen::Vector3d& t) {
            p.tractions.push_back({set, t});
          },
          py::arg("set"), py::arg("traction"), "Uniform traction (Pa) on a face set")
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
      .def("nodal_loads", &mesh::consistent_nodal_loads, "#N x 3 consistent nodal loads, N")
      .def("validate", &check, "Raise ValueError naming the first bad item");
  m.def(
      "read_hex_mesh",
      [](const std::string& path) {
        mesh::ImportedMesh r = mesh::read_hex_mesh(path);
        mesh::Problem p;
        p.mesh = std::move(r.mesh);
        p.sets = std::move(r.sets);
        return p;
      },
      py::arg("path"),
      "A Problem on the linear hexahedra of a .vtu, .vtk or .msh file (m), with the file's "
      "boundary sets (tagged quads; README: Your own mesh)");

  py::class_<Model>(m, "Model", "A registered model built on a problem (mss::ForceModel)")
      .def_readonly("name", &Model::name)
      .def_property_readonly(
          "rest_positions", [](const Model& s) { return s.model->rest_positions(); },
          "Flat 3N rest positions (x0 y0 z0 x1 ...), m")
      .def_property_readonly(
          "masses", [](const Model& s) { return s.model->masses(); }, "#N lumped masses, kg")
      .def(
          "energy", [](const Model& s, const Eigen::VectorXd& x) { return s.model->energy(x); },
          py::arg("x"), "Conservative energy at flat positions x, J")
      .def(
          "forces", [](const Model& s, const Eigen::VectorXd& x) { return s.model->forces(x); },
          py::arg("x"), "Internal forces f(x) (flat 3N, N); equilibrium f + f_ext = 0")
      .def(
          "_tangent_csc",
          [](const Model& s, const Eigen::VectorXd& x) { return csc(s.model->tangent(x)); },
          py::arg("x"));

  m.def(
      "build_model",
      [](const std::string& name, const mesh::Problem& p, const std::string& corrective,
         const std::string& mc_base) {
        check(p);
        const models::ModelEntry& e = experiments::model_registry().at(name);
        if (!e.make)
          throw InputError("model '" + name +
                           "' is solved outside the harness's solvers (deal.II): use solve()");
        models::require_accepts(e, p.mesh);
        return Model{name,
                     std::shared_ptr<mss::ForceModel>(e.make(p, settings(corrective, mc_base)))};
      },
      py::arg("model"), py::arg("problem"), py::arg("corrective") = "deformation",
      py::arg("mc_base") = "springs-volume");
  m.def(
      "solve",
      [](const std::string& name, const mesh::Problem& p, const std::string& corrective,
         const std::string& mc_base, int load_steps) {
        check(p);
        models::StaticRun r;
        {
          py::gil_scoped_release release;
          r = experiments::model_registry().solve(name, p, settings(corrective, mc_base),
                                                  load_steps);
        }
        return py::make_tuple(r.u, py::module_::import("json").attr("loads")(r.info.dump()));
      },
      py::arg("model"), py::arg("problem"), py::arg("corrective") = "deformation",
      py::arg("mc_base") = "springs-volume", py::arg("load_steps") = 1,
      "Static equilibrium: (#N x 3 displacements in m, the solver's report as a dict)");
  m.def("reference", &reference, py::arg("problem"), py::arg("tolerance") = 1e-3,
        py::arg("max_dofs") = 1500000,
        "The converged deal.II reference at the nodes (Q2/Q3 refined until the nodal "
        "displacements change by < tolerance of max |u|): dict(u, converged, final_change, table)");
  m.def("node_errors", &errors, py::arg("problem"), py::arg("u"), py::arg("u_ref"),
        "Per-node errors (model.md section 7) over the nodes not on a Dirichlet set");
  m.def("_run", &run_cli, py::arg("args"));
}
