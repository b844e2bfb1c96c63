// The transient study (transient.hpp): every model's tip history against a converged
// consistent-mass FEM reference, exact in time by mode acceleration.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/experiments/drivers/study_table.hpp"
#include "mssfem/experiments/drivers/transient.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {

double history_period(const Eigen::VectorXd& t, const Eigen::VectorXd& u) {
  if (t.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  const double mean = u.mean();
  std::vector<double> crossings;  // both directions: half a period apart
  for (Eigen::Index k = 1; k < u.size(); ++k) {
    const double a = u(k - 1) - mean, b = u(k) - mean;
    if ((a < 0 && b >= 0) || (a >= 0 && b < 0))
      crossings.push_back(t(k - 1) + (t(k) - t(k - 1)) * (-a) / (b - a));
  }
  if (crossings.size() < 2) return std::numeric_limits<double>::quiet_NaN();
  return 2 * (crossings.back() - crossings.front()) / static_cast<double>(crossings.size() - 1);
}

namespace {

// Modes kept by the reference (up to about 600 Hz, 190 f1): its truncation estimate, the
// change from keeping half of them, is in the convergence table.
constexpr int kTransientModes = 48;

const char* integrator_name(mss::Integrator i) {
  switch (i) {
    case mss::Integrator::velocity_verlet:
      return "velocity_verlet";
    case mss::Integrator::newmark:
      return "newmark";
    case mss::Integrator::implicit_euler:
      return "implicit_euler";
    case mss::Integrator::symplectic_euler:
      break;
  }
  return "symplectic_euler";
}

mesh::Problem transient_cantilever(const mesh::Resolution& r, double E, double nu) {
  mesh::Problem p = modal_cantilever(r, E, nu);
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  return p;
}

int tip_node(const mesh::HexMesh& m) {
  for (int n = 0; n < m.num_nodes(); ++n)
    if ((m.nodes.row(n) - Eigen::RowVector3d(0.4, 0, 0)).norm() < 1e-12) return n;
  throw InputError("transient: the mesh has no node at the tip corner (0.4, 0, 0)");
}

// ---- The study's state and its phases ------------------------------------------------------

struct TransientStudy {
  explicit TransientStudy(const CommonOptions& options) : o(options) {}
  const CommonOptions& o;
  CantileverStudyInputs in;
  int periods = 3;
  mesh::Resolution coarse;
  double f1 = 0, T1 = 0, duration = 0;  ///< Hz, s, s
  Eigen::VectorXd t_ref;                ///< the reference's times (T1 / 400)
  double tolerance = 0;
  std::unique_ptr<Progress> progress;
  fem_reference::ConvergedTransient ref;
  double T_ref = 0, amp_ref = 0, max_ref = 0;  ///< the reference's period, u_y range, max |u|
  CsvTable csv{{"model", "mass", "resolution", "integrator", "dt", "steps", "period_error",
                "amplitude_error", "max_error", "energy_drift"}};
  std::ostringstream md;
  nlohmann::json runs = nlohmann::json::array();
  nlohmann::json phase_seconds = nlohmann::json::object();
};

// The first period from a modal solve of Q2 on 16x4x4 (0.1 % from the converged frequency) sets
// the window and the models' time steps.
void inputs(TransientStudy& st) {
  std::filesystem::create_directories(st.o.out);
  st.in = cantilever_study_inputs(st.o);
  st.periods = st.o.quick ? 1 : 3;
  st.coarse = st.o.quick ? mesh::Resolution{4, 1, 1} : mesh::Resolution{8, 2, 2};
  const mesh::Problem ref_problem = transient_cantilever(st.coarse, st.in.E, st.in.nu);
  fem_reference::FemOptions fo;
  fo.degree = 2;
  fo.refinements = 1;
  st.f1 =
      fem_reference::solve_fem_modes(ref_problem, fo, 1, ref_problem.mesh.nodes).frequency_hz(0);
  st.T1 = 1 / st.f1;
  st.duration = st.periods * st.T1;
  const int samples = 400 * st.periods;  // the reference's history on T1/400
  st.t_ref = Eigen::VectorXd::LinSpaced(samples + 1, 0.0, st.duration);
}

// The reference is the semi-discrete FEM response, exact in time (mode acceleration), refined in
// h and p, its modal truncation checked by halving the modes kept.
void reference(TransientStudy& st) {
  const mesh::Problem ref_problem = transient_cantilever(st.coarse, st.in.E, st.in.nu);
  Eigen::MatrixX3d tip(1, 3);
  tip << 0.4, 0, 0;
  std::vector<fem_reference::TransientStep> steps;
  if (st.o.quick)
    steps = {{2, 0, 12}, {2, 1, 12}};
  else
    steps = {{2, 1, kTransientModes}, {3, 1, kTransientModes}, {2, 2, kTransientModes}};
  st.tolerance = st.o.quick ? 0.2 : 2e-3;
  st.progress = std::make_unique<Progress>(
      "transient", 1 + static_cast<int>(st.in.resolutions.size() * st.in.models.size()));
  st.ref = fem_reference::converged_transient(ref_problem, tip, st.t_ref, steps, st.tolerance);
  st.progress->step("reference, " + std::to_string(st.ref.history.dofs) + " DOFs");
  const Eigen::MatrixXd& u_ref = st.ref.history.u_at_points;
  st.T_ref = history_period(st.t_ref, u_ref.col(1));
  st.amp_ref = u_ref.col(1).maxCoeff() - u_ref.col(1).minCoeff();
  st.max_ref = u_ref.cwiseAbs().maxCoeff();
  st.md << "# Transient response\n\nThe cantilever of the modal study released from rest under "
           "gravity (-y, 9.81 m/s^2, rho = 1 kg/m^3) applied at t = 0, "
        << st.periods << " periods of the first mode (T1 = " << st.T1
        << " s); every model in its linear response. Tip corner (0.4, 0, 0). Reference: deal.II Q"
        << st.ref.history.degree << " r" << st.ref.history.refinements << " ("
        << st.ref.history.dofs << " DOFs), consistent mass, exact in time by mode acceleration "
        << "on its " << st.ref.modes.omega2.size() << " lowest modes; converged to "
        << st.ref.final_change * 100 << " % of max |u| in h and p, modal truncation "
        << st.ref.final_truncation * 100
        << " %. Errors in %: period of u_y, peak-to-peak amplitude of u_y, max-norm "
           "of the tip history against the reference's max |u|; energy drift: max |E(t) - E(0)| "
           "/ max strain energy.\n\n| model | mass | resolution | integrator | period | "
           "amplitude | max | energy drift |\n|---|---|---|---|---|---|---|---|\n";
}

// One model, mass and integrator: its errors against the reference at its own times.
void measure(TransientStudy& st, const std::string& stem, const std::string& res,
             mss::Integrator integ, const models::TransientRun& r, nlohmann::json& run) {
  const Eigen::MatrixXd r_at = fem_reference::mode_acceleration_history(st.ref.modes, r.time);
  const double period_error = (history_period(r.time, r.u.col(1)) - st.T_ref) / st.T_ref;
  const double amplitude_error = (r.u.col(1).maxCoeff() - r.u.col(1).minCoeff()) / st.amp_ref - 1;
  const double max_error = (r.u - r_at).cwiseAbs().maxCoeff() / st.max_ref;
  const double w_max = r.strain.cwiseAbs().maxCoeff();
  const double drift =
      (r.energy.array() - r.energy(0)).abs().maxCoeff() / (w_max > 0 ? w_max : 1.0);
  const long long n_steps = r.time.size() - 1;
  const std::string mass = run["mass"].get<std::string>(), m = run["model"].get<std::string>();
  st.csv.add({m, mass, res, integrator_name(integ), r.dt, n_steps, period_error, amplitude_error,
              max_error, drift});
  char line[256];
  std::snprintf(line, sizeof line, "| %s | %s | %s | %s | %+.2f | %+.2f | %.2f | %.2e |\n",
                m.c_str(), mass.c_str(), res.c_str(), integrator_name(integ), 100 * period_error,
                100 * amplitude_error, 100 * max_error, drift);
  st.md << line;
  run["dt"] = r.dt;
  run["steps"] = n_steps;
  run["period_error"] = period_error;
  run["amplitude_error"] = amplitude_error;
  run["max_error"] = max_error;
  run["energy_drift"] = drift;
  run["solver"] = r.info;
  if (!st.o.node_files) return;
  CsvTable h({"t", "ux", "uy", "uz", "ux_ref", "uy_ref", "uz_ref"});
  for (Eigen::Index k = 0; k < r.time.size(); ++k)
    h.add({r.time(k), r.u(k, 0), r.u(k, 1), r.u(k, 2), r_at(k, 0), r_at(k, 1), r_at(k, 2)});
  h.write(st.o.out + "/transient_" + stem + "_" + res + "_" + integrator_name(integ) + ".csv");
}

void run_one(TransientStudy& st, const mesh::Problem& p, const std::string& res, int node,
             const std::string& m, models::MassKind mass, mss::Integrator integ) {
  const models::ModelEntry& e = registry::model_registry().at(m);
  models::TransientRequest q;
  q.mass = mass;
  q.integrator = integ;
  q.dt = integ == mss::Integrator::velocity_verlet ? 0.0 : st.T1 / 200;
  q.duration = st.duration;
  q.nodes = {node};
  nlohmann::json run = {{"model", m},
                        {"mass", models::to_string(mass)},
                        {"resolution", res},
                        {"integrator", integrator_name(integ)}};
  models::TransientRun r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r = registry::model_registry().transient(m, p, st.in.settings, q);
  } catch (const InputError& ex) {
    run["note"] = std::string("refused: ") + ex.what();
  } catch (const SolverError& ex) {
    run["note"] = std::string("solver failed: ") + ex.what();
  }
  run["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.time.size() > 0)
    measure(st, m + (e.masses.size() > 1 ? "-" + models::to_string(mass) : ""), res, integ, r, run);
  st.runs.push_back(run);
}

void model_runs(TransientStudy& st) {
  const std::vector<mss::Integrator> integrators = {
      mss::Integrator::velocity_verlet, mss::Integrator::newmark, mss::Integrator::implicit_euler};
  for (const auto& res_n : st.in.resolutions) {
    const mesh::Problem p = transient_cantilever(res_n, st.in.E, st.in.nu);
    const std::string res = resolution_label(res_n);
    const int node = tip_node(p.mesh);
    for (const auto& m : st.in.models) {
      const models::ModelEntry& e = registry::model_registry().at(m);
      if (!models::accepts(e, p.mesh)) continue;
      for (models::MassKind mass : e.masses)
        for (mss::Integrator integ : integrators)
          if (mass != models::MassKind::consistent || integ == mss::Integrator::newmark)
            run_one(st, p, res, node, m, mass, integ);
      st.progress->step(m + " " + res);
    }
  }
}

nlohmann::json reference_json(const TransientStudy& st) {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : st.ref.table)
    table.push_back({{"degree", row.step.degree},
                     {"refinements", row.step.refinements},
                     {"modes", row.step.modes},
                     {"highest_frequency_hz", row.highest_hz},
                     {"dofs", row.dofs},
                     {"change", row.change},
                     {"truncation", row.truncation},
                     {"seconds", row.seconds}});
  return {{"degree", st.ref.history.degree},
          {"refinements", st.ref.history.refinements},
          {"coarse_mesh", resolution_label(st.coarse)},
          {"dofs", st.ref.history.dofs},
          {"method", "mode acceleration (exact in time), consistent mass"},
          {"modes", st.ref.modes.omega2.size()},
          {"period_s", st.T_ref},
          {"tolerance", st.tolerance},
          {"converged", st.ref.converged},
          {"final_change", st.ref.final_change},
          {"final_truncation", st.ref.final_truncation},
          {"convergence", table}};
}

void write(TransientStudy& st) {
  const std::string& out = st.o.out;
  st.csv.write(out + "/transient.csv");
  CsvTable ref_csv({"t", "ux", "uy", "uz"});
  const Eigen::MatrixXd& u_ref = st.ref.history.u_at_points;
  for (Eigen::Index k = 0; k < st.t_ref.size(); ++k)
    ref_csv.add({st.t_ref(k), u_ref(k, 0), u_ref(k, 1), u_ref(k, 2)});
  ref_csv.write(out + "/transient_reference.csv");
  write_atomically(out + "/transient.md", [&](std::ostream& os) {
    os << st.md.str() << "\nReference convergence:\n\n```\n" << st.ref.table_text() << "```\n";
  });
  nlohmann::json j = run_record("transient");
  j["options"] = options_json(st.o);
  j["inputs"] = {{"geometry", "box [0,0.4]x[0,0.1]x[0,0.1] m"},
                 {"boundary", "x=0 clamped"},
                 {"load", "gravity -y 9.81 m/s^2 applied at t = 0 (dead load), from rest"},
                 {"material", {{"E", st.in.E}, {"nu", st.in.nu}, {"rho", 1.0}}},
                 {"response", "linear (rest tangent)"},
                 {"first_frequency_hz", st.f1},
                 {"duration_s", st.duration},
                 {"implicit_dt_s", st.T1 / 200},
                 {"explicit_dt", "0.9 x the Gershgorin stable step"},
                 {"tip", {0.4, 0, 0}},
                 {"models", st.in.models}};
  j["inputs"].update(st.in.settings.json(registry::model_registry().options()));
  j["reference"] = reference_json(st);
  j["runs"] = st.runs;
  j["phase_seconds"] = st.phase_seconds;
  write_json(out + "/transient.json", j);
}

}  // namespace

void run_transient(const CommonOptions& o) {
  TransientStudy st(o);
  run_phases(
      st,
      {{"inputs", inputs}, {"reference", reference}, {"model runs", model_runs}, {"write", write}});
}

}  // namespace mssfem::experiments
