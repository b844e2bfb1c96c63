// The Python module's motion: a registered model's nonlinear dynamics (mss::simulate), its
// natural modes and its linear transient response (the registry's modal and transient runs,
// which the modal and transient studies use).
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/registry/model_list.hpp"

namespace py = pybind11;

namespace mssfem::python {
namespace {

py::object json_of(const nlohmann::json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

}  // namespace

py::array_t<double> frames(const std::vector<Eigen::VectorXd>& u, int num_nodes) {
  py::array_t<double> out({static_cast<py::ssize_t>(u.size()), static_cast<py::ssize_t>(num_nodes),
                           static_cast<py::ssize_t>(3)});
  double* d = out.mutable_data();
  for (const auto& f : u) d = std::copy(f.data(), f.data() + f.size(), d);
  return out;
}

namespace {

/// Mode shapes (3N by k, node-major columns) as k x N x 3.
py::array_t<double> shapes(const Eigen::MatrixXd& s, int num_nodes) {
  std::vector<Eigen::VectorXd> cols;
  for (Eigen::Index k = 0; k < s.cols(); ++k) cols.emplace_back(s.col(k));
  return frames(cols, num_nodes);
}

py::dict simulate(const std::string& name, const mesh::Problem& p, const std::string& integrator,
                  double dt, int steps, int every, double alpha, double beta,
                  const std::string& linear, const py::kwargs& options) {
  mesh::validate(p);
  if (steps < 1) throw InputError("simulate: steps = " + std::to_string(steps) + " must be >= 1");
  if (every < 1)
    throw InputError("simulate: record_every = " + std::to_string(every) + " must be >= 1");
  mss::DynamicsOptions opt;
  opt.integrator = mss::kIntegrators.parse(integrator);
  opt.dt = dt;
  opt.steps = steps;
  opt.alpha = alpha;
  opt.beta = beta;
  opt.linear = mss::kLinearSolvers.parse(linear);
  const auto model = registry::model_registry().build(name, p, settings(options, "simulate"));
  const mss::DynamicsProblem held = mss::DynamicsProblem::held(
      mesh::dirichlet_dofs(p), mss::flatten(mesh::consistent_nodal_loads(p)));
  const Eigen::VectorXd X = model->rest_positions();
  std::vector<double> time, kinetic, strain, total;
  std::vector<Eigen::VectorXd> u;
  opt.callback = [&](const mss::DynamicsState& s) {
    if (s.step % every == 0 || s.step == steps) {
      time.push_back(s.time);
      kinetic.push_back(s.kinetic);
      strain.push_back(s.spring_energy);
      total.push_back(s.total_energy);
      u.emplace_back(*s.x - X);
    }
    return true;
  };
  mss::DynamicsResult r;
  {
    py::gil_scoped_release release;
    r = mss::simulate(*model, held, opt);
  }
  return py::dict(py::arg("time") = time, py::arg("u") = frames(u, p.mesh.num_nodes()),
                  py::arg("kinetic") = kinetic, py::arg("strain_energy") = strain,
                  py::arg("total_energy") = total, py::arg("dt") = r.dt,
                  py::arg("stable_dt") = r.stable_dt, py::arg("steps") = r.steps,
                  py::arg("newton_iterations") = r.newton_iterations,
                  py::arg("factorizations") = r.factorizations,
                  py::arg("linear_iterations") = r.linear_iterations,
                  py::arg("linear_solver") = r.linear_solver);
}

}  // namespace

void bind_dynamics(py::module_& m) {
  m.def("simulate", &simulate, py::arg("model"), py::arg("problem"),
        py::arg("integrator") = "velocity_verlet", py::arg("dt") = 0.0, py::arg("steps") = 1000,
        py::arg("record_every") = 1, py::arg("alpha") = 0.0, py::arg("beta") = 0.0,
        py::arg("linear") = "automatic",
        "Nonlinear dynamics of a registered model (lumped masses from rho) from rest under the "
        "problem's loads, applied at t = 0 and held, Dirichlet sets held at their values. "
        "integrator: symplectic_euler, velocity_verlet, implicit_euler, newmark; dt = 0: 0.9 of "
        "the stable step (explicit schemes); alpha, beta: Rayleigh damping (1/s, s). Returns "
        "dict(time, u: #frames x N x 3 displacements in m, kinetic, strain_energy, total_energy "
        "in J, dt, stable_dt, steps, newton_iterations, linear_solver, ...), a frame every "
        "record_every steps and the last one; keywords set the model's options (corrective=, "
        "mc_base=, ...: `mssfem models`)");
  m.def(
      "modes",
      [](const std::string& name, const mesh::Problem& p, int n, const std::string& mass,
         const py::kwargs& options) {
        mesh::validate(p);
        const models::ModelSettings s = settings(options, "modes");
        models::ModalRun r;
        {
          py::gil_scoped_release release;
          r = registry::model_registry().modal(name, p, s, models::kMassKinds.parse(mass), n);
        }
        return py::dict(py::arg("frequency_hz") = r.frequency_hz,
                        py::arg("shapes") = shapes(r.shapes, p.mesh.num_nodes()),
                        py::arg("info") = json_of(r.info));
      },
      py::arg("model"), py::arg("problem"), py::arg("n") = 6, py::arg("mass") = "lumped",
      "The n lowest natural modes about rest, Dirichlet sets held: dict(frequency_hz, shapes: "
      "n x N x 3 mass-normalised, info); mass 'lumped' or 'consistent' (finite elements); "
      "keywords set the model's options");
  m.def(
      "transient",
      [](const std::string& name, const mesh::Problem& p, double duration, double dt,
         const std::string& integrator, const std::string& mass, const std::vector<int>& nodes,
         const py::kwargs& options) {
        mesh::validate(p);
        const models::ModelSettings s = settings(options, "transient");
        models::TransientRequest q;
        q.duration = duration;
        q.dt = dt;
        q.integrator = mss::kIntegrators.parse(integrator);
        q.mass = models::kMassKinds.parse(mass);
        q.nodes = nodes;
        models::TransientRun r;
        {
          py::gil_scoped_release release;
          r = registry::model_registry().transient(name, p, s, q);
        }
        return py::dict(py::arg("time") = r.time, py::arg("u") = r.u,
                        py::arg("total_energy") = r.energy, py::arg("strain_energy") = r.strain,
                        py::arg("dt") = r.dt, py::arg("info") = json_of(r.info));
      },
      py::arg("model"), py::arg("problem"), py::arg("duration"), py::arg("dt") = 0.0,
      py::arg("integrator") = "newmark", py::arg("mass") = "lumped",
      py::arg("nodes") = std::vector<int>{},
      "The linear response from rest to the problem's body loads applied at t = 0 and held (as "
      "the transient study runs it): dict(time, u: #steps x 3 len(nodes) (u_x, u_y, u_z of each "
      "node, m), total_energy, strain_energy, dt, info); keywords set the model's options");
}

}  // namespace mssfem::python
