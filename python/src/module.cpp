// The Python module `mssfem` (its pure-Python part is python/mssfem/__init__.py): problems,
// the model registry, static solves, the converged FEM reference, per-node errors, and the
// command line itself. InputError surfaces as ValueError, SolverError as mssfem.SolverError.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "mssfem/cli/cli.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/results/error_metrics.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/results/runtime_info.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/mesh_import.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/registry/model_list.hpp"

namespace py = pybind11;
using namespace mssfem;

models::ModelSettings python::settings(const py::kwargs& options, const std::string& function) {
  const models::Registry& r = registry::model_registry();
  models::ModelSettings s;
  for (const auto& [key, value] : options) {
    const std::string k = py::str(key);
    const models::ModelOption* o = nullptr;
    for (const models::ModelOption& c : r.options())
      if (c.field() == k) o = &c;
    if (!o) {
      std::string known;
      for (const models::ModelOption& c : r.options())
        known += (known.empty() ? "" : ", ") + c.field();
      throw InputError(function + ": '" + k + "' is not a model option (" + known + ")");
    }
    const std::string what = function + "(" + k + "=...)";
    if (py::isinstance<py::str>(value))
      s.set(*o, o->parse(value.cast<std::string>(), what));
    else if (o->kind != models::ModelOption::Kind::choice && py::isinstance<py::int_>(value))
      s.set(*o, o->parse(std::to_string(value.cast<long long>()), what));
    else if (o->kind == models::ModelOption::Kind::real && py::isinstance<py::float_>(value))
      s.set(*o, value.cast<double>());
    else
      throw InputError(what + ": expected " +
                       (o->kind == models::ModelOption::Kind::choice
                            ? "one of " + o->admissible()
                            : "a number from " + o->admissible()));
  }
  return s;
}

namespace {

/// The problem's input checks before any solve (mesh::validate: InputError naming the item).
void check(const mesh::Problem& p) {
  mesh::validate(p);
}

std::vector<std::string> option_names(const models::ModelEntry& e) {
  std::vector<std::string> out;
  for (const auto& o : e.options) out.push_back(o.name);
  return out;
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

py::list table_of(const std::vector<fem_reference::ConvergenceRow>& rows) {
  py::list table;
  for (const auto& row : rows)
    table.append(py::dict(py::arg("degree") = row.degree, py::arg("refinements") = row.refinements,
                          py::arg("dofs") = row.dofs, py::arg("change") = row.change,
                          py::arg("max_abs_u") = row.max_abs_u,
                          py::arg("newton_iterations") = row.newton_iterations,
                          py::arg("seconds") = row.seconds, py::arg("solver") = row.solver));
  return table;
}

fem_reference::ConvergenceOptions convergence(double tolerance, long long max_dofs) {
  if (!(tolerance > 0) || !(tolerance < 1))
    throw InputError("reference: tolerance = " + std::to_string(tolerance) +
                     " must be in (0, 1) (a fraction of max |u|)");
  if (max_dofs < 1) throw InputError("reference: max_dofs must be >= 1");
  fem_reference::ConvergenceOptions co;
  co.tolerance = tolerance;
  co.max_dofs = max_dofs;
  return co;
}

py::dict reference(const mesh::Problem& p, double tolerance, long long max_dofs,
                   const std::optional<Eigen::MatrixX3d>& points) {
  check(p);
  const fem_reference::ConvergenceOptions co = convergence(tolerance, max_dofs);
  fem_reference::ConvergedReference r;
  {
    py::gil_scoped_release release;
    r = fem_reference::converged_reference(p, points ? *points : p.mesh.nodes, co);
  }
  return py::dict(py::arg("u") = r.solution.u_at_points, py::arg("converged") = r.converged,
                  py::arg("final_change") = r.final_change, py::arg("table") = table_of(r.table));
}

py::dict finite_strain_reference(const mesh::Problem& p, const std::string& law, double tolerance,
                                 long long max_dofs, int load_steps) {
  check(p);
  fem_reference::ConvergenceOptions co = convergence(tolerance, max_dofs);
  co.fem.direct_max_dofs = 100000;  // as the studies: CHOLMOD per Newton step up to 1e5 DOFs
  fem_reference::FiniteStrainOptions fs;
  fs.law = materials::parse_law(law);
  if (load_steps < 1) throw InputError("finite_strain_reference: load_steps must be >= 1");
  fs.load_steps = load_steps;
  fem_reference::ConvergedFiniteStrain r;
  {
    py::gil_scoped_release release;
    r = fem_reference::converged_finite_strain(p, p.mesh.nodes, co, fs);
  }
  return py::dict(py::arg("u") = r.solution.fem.u_at_points, py::arg("converged") = r.converged,
                  py::arg("final_change") = r.final_change, py::arg("table") = table_of(r.table),
                  py::arg("law") = r.solution.law, py::arg("min_J") = r.solution.min_J);
}

py::dict reference_modes(const mesh::Problem& p, int n, double tolerance, long long max_dofs) {
  check(p);
  const fem_reference::ConvergenceOptions co = convergence(tolerance, max_dofs);
  fem_reference::ConvergedModes r;
  {
    py::gil_scoped_release release;
    r = fem_reference::converged_modes(p, n, p.mesh.nodes, co);
  }
  std::vector<Eigen::VectorXd> shapes;
  for (const auto& phi : r.modes.shapes_at_points) shapes.push_back(mss::flatten(phi));
  return py::dict(py::arg("frequency_hz") = r.modes.frequency_hz,
                  py::arg("shapes") = python::frames(shapes, p.mesh.num_nodes()),
                  py::arg("converged") = r.converged, py::arg("final_change") = r.final_change,
                  py::arg("dofs") = r.modes.dofs);
}

/// A study's problems: the paper's structural studies by name, or a parameter file's study.
struct Study {
  experiments::StructuralSpec spec;
  experiments::CommonOptions options;  ///< with the parameter file's reference settings
};

Study study(const std::string& name, std::optional<double> E, std::optional<double> nu) {
  Study s;
  s.options.E = E;
  s.options.nu = nu;
  if (name == "cantilever") {
    s.spec = experiments::cantilever_spec(s.options);
  } else if (name == "shear-beam") {
    s.spec = experiments::shear_beam_spec(s.options);
  } else if (name == "l-shape") {
    s.spec = experiments::l_shape_spec(s.options);
  } else if (name.size() > 4 && name.substr(name.size() - 4) == ".prm") {
    if (E || nu) throw InputError("study: E and nu of a parameter file are set in the file");
    s.spec = experiments::read_parameter_file(name, s.options);
  } else {
    throw InputError("study '" + name +
                     "' is unknown; expected cantilever, shear-beam, l-shape or a .prm file");
  }
  return s;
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
  return cli::cli_main(static_cast<int>(argv.size()), argv.data());
}

// InputError as ValueError, SolverError as mssfem.SolverError; deal.II's MPI.
void bind_errors(py::module_& m) {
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
}

// The registry: its models, a model built on a problem, static solves; imported meshes.
void bind_models(py::module_& m) {
  m.def("commit", &experiments::commit_id, "The git commit the module was built from");
  m.def(
      "models",
      [] {
        py::list out;
        for (const auto& e : registry::model_registry().entries())
          out.append(py::dict(py::arg("name") = e.name, py::arg("description") = e.description,
                              py::arg("options") = option_names(e),
                              py::arg("nonlinear") = e.geometrically_nonlinear,
                              py::arg("force_model") = static_cast<bool>(e.make)));
        return out;
      },
      "The registered models, in the studies' order: name, description, options, nonlinear");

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
      "boundary sets (tagged quads; docs/meshes.md)");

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
      [](const std::string& name, const mesh::Problem& p, const py::kwargs& options) {
        check(p);
        const models::ModelSettings s = python::settings(options, "build_model");
        const models::ModelEntry& e = registry::model_registry().at(name);
        if (!e.make)
          throw InputError("model '" + name +
                           "' is solved outside the harness's solvers (deal.II): use solve()");
        models::require_accepts(e, p.mesh);
        return Model{name, std::shared_ptr<mss::ForceModel>(e.make(p, s))};
      },
      py::arg("model"), py::arg("problem"),
      "The registered model built on a problem; keywords set its options (corrective=, "
      "mc_base=, ...: `mssfem models`)");
  m.def(
      "solve",
      [](const std::string& name, const mesh::Problem& p, int load_steps,
         const py::kwargs& options) {
        check(p);
        const models::ModelSettings s = python::settings(options, "solve");
        models::StaticRun r;
        {
          py::gil_scoped_release release;
          r = registry::model_registry().solve(name, p, s, load_steps);
        }
        return py::make_tuple(r.u, py::module_::import("json").attr("loads")(r.info.dump()));
      },
      py::arg("model"), py::arg("problem"), py::arg("load_steps") = 1,
      "Static equilibrium: (#N x 3 displacements in m, the solver's report as a dict); "
      "keywords set the model's options (corrective=, mc_base=, ...)");
}

// The converged deal.II references: linear, finite strain, modes.
void bind_references(py::module_& m) {
  m.def("reference", &reference, py::arg("problem"), py::arg("tolerance") = 1e-3,
        py::arg("max_dofs") = 1500000, py::arg("points") = std::nullopt,
        "The converged deal.II reference at the nodes, or at points (#P x 3 rest positions "
        "inside the mesh, e.g. a finer mesh's nodes): Q2/Q3 refined until the displacements "
        "there change by < tolerance of max |u|; dict(u, converged, final_change, table)");
  m.def("finite_strain_reference", &finite_strain_reference, py::arg("problem"),
        py::arg("law") = "svk", py::arg("tolerance") = 1e-3,
        py::arg("max_dofs") = experiments::kFiniteStrainMaxDofs, py::arg("load_steps") = 4,
        "The converged finite-strain deal.II reference at the nodes (total Lagrangian, dead "
        "loads; law svk, neo-hookean or decoupled-neo-hookean), refined as reference(): "
        "dict(u, converged, final_change, table, law, min_J)");
  m.def("reference_modes", &reference_modes, py::arg("problem"), py::arg("n") = 6,
        py::arg("tolerance") = 1e-3, py::arg("max_dofs") = 1500000,
        "The n lowest natural modes of the deal.II reference (consistent mass), refined until "
        "every frequency changes by < tolerance: dict(frequency_hz, shapes: n x N x 3 at the "
        "nodes, converged, final_change, dofs)");
}

// The paper's studies and parameter files, per-node errors, the command line.
void bind_studies(py::module_& m) {
  py::class_<Study>(m, "Study", "A structural study: its problem at each resolution")
      .def_property_readonly("name", [](const Study& s) { return s.spec.name; })
      .def_property_readonly(
          "resolutions", [](const Study& s) { return s.spec.resolutions; },
          "Resolution labels, coarsest first")
      .def_property_readonly(
          "models", [](const Study& s) { return s.spec.models; },
          "The models it compares (empty: every registered one)")
      .def_property_readonly("corrective",
                             [](const Study& s) {
                               const auto& o = *registry::model_registry().option("corrective");
                               return o.text(s.spec.settings.value(o));
                             })
      .def_property_readonly("reference_tolerance",
                             [](const Study& s) { return s.options.reference_tolerance; })
      .def(
          "problem",
          [](const Study& s, const std::string& resolution) {
            const auto& r = s.spec.resolutions;
            if (std::find(r.begin(), r.end(), resolution) == r.end()) {
              std::string list;
              for (const auto& x : r) list += (list.empty() ? "" : ", ") + x;
              throw InputError("study '" + s.spec.name + "': resolution '" + resolution +
                               "' is not one of " + list);
            }
            return s.spec.build(resolution);
          },
          py::arg("resolution"), "The study's problem at one of its resolutions");
  m.def("study", &study, py::arg("name"), py::arg("E") = std::nullopt, py::arg("nu") = std::nullopt,
        "A study's problems exactly as the command line builds them: 'cantilever', "
        "'shear-beam', 'l-shape' (E, nu override the defaults), or a study parameter file (.prm)");
  m.def("node_errors", &errors, py::arg("problem"), py::arg("u"), py::arg("u_ref"),
        "Per-node errors (model.md section 7) over the nodes not on a Dirichlet set");
  m.def("_run", &run_cli, py::arg("args"));
}

}  // namespace

PYBIND11_MODULE(_mssfem, m) {
  m.doc() = "mssfem: calibrated mass-spring systems checked against deal.II finite elements";
  bind_errors(m);
  python::bind_problem(m);
  python::bind_dynamics(m);
  bind_models(m);
  bind_references(m);
  bind_studies(m);
}
