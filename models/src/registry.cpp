// The model registry (registry.hpp).
#include "mssfem/models/registry.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "mssfem/mesh/error.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/forces/linearized.hpp"
#include "mssfem/mss/solvers/modal.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::models {

StaticRun solve_with_force_model(mss::ForceModel& model, const mesh::Problem& problem,
                                 int load_steps) {
  mss::StaticOptions so;
  so.load_steps = load_steps;
  const mss::StaticResult s =
      mss::solve_static(model, mss::flatten(mesh::consistent_nodal_loads(problem)),
                        mesh::dirichlet_dofs(problem), so);
  return static_run(s, load_steps);
}

StaticRun static_run(const mss::StaticResult& s, int load_steps) {
  StaticRun r;
  r.u = s.displacements;
  int iters = 0;
  for (int i : s.iterations) iters += i;
  r.info = {{"linear_solver", s.linear_solver},
            {"newton_iterations", iters},
            {"load_steps", load_steps},
            {"singular", s.singular}};
  return r;
}

bool accepts(const ModelEntry& entry, const mesh::HexMesh& mesh) {
  return !entry.box_bricks_only || mesh::is_box_mesh(mesh);
}

void require_accepts(const ModelEntry& entry, const mesh::HexMesh& mesh) {
  if (!accepts(entry, mesh)) mesh::require_box_mesh(mesh, "model '" + entry.name + "'");
}

namespace {

bool same_declaration(const ModelOption& a, const ModelOption& b) {
  if (a.prm_key != b.prm_key || a.kind != b.kind || a.default_value != b.default_value ||
      a.min != b.min || a.max != b.max || a.keywords.size() != b.keywords.size())
    return false;
  for (size_t k = 0; k < a.keywords.size(); ++k)
    if (a.keywords[k].name != b.keywords[k].name || a.keywords[k].value != b.keywords[k].value)
      return false;
  return true;
}

}  // namespace

void Registry::add(ModelEntry entry) {
  if (entry.name.empty()) throw std::invalid_argument("Registry::add: a model needs a name");
  if (contains(entry.name))
    throw std::invalid_argument("Registry::add: model '" + entry.name + "' is already registered");
  if (!entry.make && !entry.solve)
    throw std::invalid_argument("Registry::add: model '" + entry.name +
                                "' has neither a factory nor a solver");
  std::vector<ModelOption> added;
  for (const ModelOption& o : entry.options) {
    if (o.name.empty() || o.prm_key.empty())
      throw std::invalid_argument("Registry::add: model '" + entry.name +
                                  "' declares an option without a name or a key");
    const ModelOption* known = option(o.name);
    if (!known) {
      added.push_back(o);
    } else if (!same_declaration(*known, o)) {
      throw std::invalid_argument("Registry::add: model '" + entry.name + "' declares option '" +
                                  o.name + "' unlike the model that declared it first");
    }
  }
  options_.insert(options_.end(), added.begin(), added.end());
  entries_.push_back(std::move(entry));
}

const ModelOption* Registry::option(const std::string& name) const {
  for (const ModelOption& o : options_)
    if (o.name == name) return &o;
  return nullptr;
}

bool Registry::contains(const std::string& name) const {
  for (const auto& e : entries_)
    if (e.name == name) return true;
  return false;
}

const ModelEntry& Registry::at(const std::string& name) const {
  for (const auto& e : entries_)
    if (e.name == name) return e;
  std::string all;
  for (const auto& e : entries_) all += (all.empty() ? "" : ", ") + e.name;
  throw InputError("model '" + name + "' is not registered (registered: " + all + ")");
}

std::vector<std::string> Registry::names() const {
  std::vector<std::string> n;
  for (const auto& e : entries_) n.push_back(e.name);
  return n;
}

std::unique_ptr<mss::ForceModel> Registry::build(const std::string& name,
                                                 const mesh::Problem& problem,
                                                 const ModelSettings& settings) const {
  const ModelEntry& e = at(name);
  if (!e.make)
    throw InputError("model '" + name + "' has no force model here (it is solved by deal.II)");
  require_accepts(e, problem.mesh);
  return e.make(problem, settings);
}

StaticRun Registry::solve_linear(const std::string& name, const mesh::Problem& problem,
                                 const ModelSettings& settings) const {
  const ModelEntry& e = at(name);
  require_accepts(e, problem.mesh);
  if (!e.make) return e.solve(problem, settings, 1);
  mesh::validate(problem);
  std::unique_ptr<mss::ForceModel> model = e.make(problem, settings);
  const mss::StaticResult s = mss::solve_linear_response(
      *model, mss::flatten(mesh::consistent_nodal_loads(problem)), mesh::dirichlet_dofs(problem));
  StaticRun r = static_run(s, 1);
  r.info["response"] = "linear";
  return r;
}

ModalRun modal_of_force_model(const mss::ForceModel& model, const mesh::Problem& problem,
                              MassKind mass, int modes) {
  std::vector<int> fixed;
  for (const auto& d : mesh::dirichlet_dofs(problem)) fixed.push_back(d.first);
  mss::ModalOptions o;
  o.modes = modes;
  mss::SparseMatrix M;
  if (mass == MassKind::consistent) M = q1_consistent_mass(problem.mesh, problem.material.rho);
  const mss::ModalResult m =
      mss::modal_analysis(model, fixed, o, mass == MassKind::consistent ? &M : nullptr);
  ModalRun r;
  r.frequency_hz = m.frequency_hz;
  r.shapes = m.shapes;
  r.info = {{"solver", m.solver},
            {"free_dofs", m.free_dofs},
            {"antisymmetry", m.antisymmetry},
            {"lanczos_restarts", m.iterations},
            {"mass", to_string(mass)}};
  return r;
}

TransientRun transient_of_force_model(const mss::ForceModel& model, const mesh::Problem& problem,
                                      const TransientRequest& q) {
  if (q.mass != MassKind::lumped)
    throw InputError("transient: the mass-spring time integrators use lumped masses only");
  if (!(q.duration > 0) || !std::isfinite(q.duration))
    throw InputError("transient: duration = " + std::to_string(q.duration) + " s must be > 0");
  for (int n : q.nodes)
    if (n < 0 || n >= model.num_nodes())
      throw InputError("transient: node " + std::to_string(n) + " is not a mesh node");
  mss::LinearizedModel lin(model);
  mss::DynamicsOptions o;
  o.integrator = q.integrator;
  o.dt = q.dt;
  if (o.dt == 0 && q.integrator != mss::Integrator::velocity_verlet)
    throw InputError("transient: an implicit integrator needs dt > 0");
  const std::vector<int> fixed = [&] {
    std::vector<int> f;
    for (const auto& d : mesh::dirichlet_dofs(problem)) f.push_back(d.first);
    return f;
  }();
  const double dt = o.dt > 0 ? o.dt : 0.9 * mss::stable_time_step(lin, fixed);
  o.dt = dt;
  o.steps = checked_count(q.duration / dt, "transient: steps = duration / dt");
  TransientRun r;
  r.dt = dt;
  r.time.resize(o.steps + 1);
  r.u.resize(o.steps + 1, 3 * static_cast<Eigen::Index>(q.nodes.size()));
  r.energy.resize(o.steps + 1);
  r.strain.resize(o.steps + 1);
  const Eigen::VectorXd& X = lin.rest_positions();
  o.callback = [&](const mss::DynamicsState& st) {
    r.time(st.step) = st.time;
    r.energy(st.step) = st.total_energy;
    r.strain(st.step) = st.spring_energy;
    for (size_t i = 0; i < q.nodes.size(); ++i)
      r.u.block<1, 3>(st.step, 3 * static_cast<Eigen::Index>(i)) =
          (st.x->segment<3>(3 * q.nodes[i]) - X.segment<3>(3 * q.nodes[i])).transpose();
    return true;
  };
  mss::DynamicsProblem held;  // the Dirichlet DOFs held at rest, the body loads from t = 0
  held.prescribed.dofs = fixed;
  held.load.constant = mss::flatten(mesh::consistent_nodal_loads(problem));
  const mss::DynamicsResult res = mss::simulate(lin, held, o);
  r.info = {{"integrator", mss::kIntegrators.name(q.integrator)},
            {"dt", dt},
            {"stable_dt", res.stable_dt},
            {"steps", res.steps},
            {"mass", "lumped"},
            {"antisymmetry", lin.antisymmetry()},
            {"factorizations", res.factorizations}};
  return r;
}

TransientRun Registry::transient(const std::string& name, const mesh::Problem& problem,
                                 const ModelSettings& settings, const TransientRequest& q) const {
  const ModelEntry& e = at(name);
  require_accepts(e, problem.mesh);
  if (std::find(e.masses.begin(), e.masses.end(), q.mass) == e.masses.end())
    throw InputError("model '" + name + "' offers no " + to_string(q.mass) + " mass matrix");
  if (!(problem.material.rho > 0))
    throw InputError("transient run of model '" + name +
                     "': density rho = " + std::to_string(problem.material.rho) + " must be > 0");
  if (e.transient) return e.transient(problem, settings, q);
  mesh::validate(problem);
  std::unique_ptr<mss::ForceModel> model = e.make(problem, settings);
  return transient_of_force_model(*model, problem, q);
}

std::string to_string(MassKind m) {
  return kMassKinds.name(m);
}

ModalRun Registry::modal(const std::string& name, const mesh::Problem& problem,
                         const ModelSettings& settings, MassKind mass, int modes) const {
  const ModelEntry& e = at(name);
  require_accepts(e, problem.mesh);
  if (std::find(e.masses.begin(), e.masses.end(), mass) == e.masses.end())
    throw InputError("model '" + name + "' offers no " + to_string(mass) + " mass matrix");
  if (!(problem.material.rho > 0))
    throw InputError("modal analysis of model '" + name +
                     "': density rho = " + std::to_string(problem.material.rho) + " must be > 0");
  if (e.modal) return e.modal(problem, settings, mass, modes);
  mesh::validate(problem);
  std::unique_ptr<mss::ForceModel> model = e.make(problem, settings);
  return modal_of_force_model(*model, problem, mass, modes);
}

void Registry::validate(const std::string& name, const mesh::Problem& problem,
                        const ModelSettings& settings) const {
  const ModelEntry& e = at(name);
  require_accepts(e, problem.mesh);
  if (e.validate)
    e.validate(problem, settings);
  else if (e.make)
    (void)e.make(problem, settings);
}

StaticRun Registry::solve(const std::string& name, const mesh::Problem& problem,
                          const ModelSettings& settings, int load_steps) const {
  const ModelEntry& e = at(name);
  require_accepts(e, problem.mesh);
  if (e.solve) return e.solve(problem, settings, load_steps);
  mesh::validate(problem);
  std::unique_ptr<mss::ForceModel> model = e.make(problem, settings);
  return solve_with_force_model(*model, problem, load_steps);
}

}  // namespace mssfem::models
