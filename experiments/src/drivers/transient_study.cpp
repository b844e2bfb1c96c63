// The transient study (transient.hpp): every model's tip history against a converged
// consistent-mass FEM reference, exact in time by mode acceleration.
#include "mssfem/experiments/drivers/transient.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"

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

}  // namespace

void run_transient(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  const CantileverStudyInputs in = cantilever_study_inputs(o);
  const double E = in.E, nu = in.nu;
  const models::ModelSettings& settings = in.settings;
  const std::vector<std::string>& names = in.models;
  const std::vector<mesh::Resolution>& resolutions = in.resolutions;
  const int periods = o.quick ? 1 : 3;

  // The first period from a modal solve of Q2 on 16x4x4 (0.1 % from the converged frequency)
  // sets the window and the models' time steps. The reference is the semi-discrete FEM
  // response, exact in time (mode acceleration), refined in h and p, its modal truncation
  // checked by halving the modes kept.
  const mesh::Resolution coarse = o.quick ? mesh::Resolution{4, 1, 1} : mesh::Resolution{8, 2, 2};
  const mesh::Problem ref_problem = transient_cantilever(coarse, E, nu);
  fem_reference::FemOptions fo;
  fo.degree = 2;
  fo.refinements = 1;
  const double f1 =
      fem_reference::solve_fem_modes(ref_problem, fo, 1, ref_problem.mesh.nodes).frequency_hz(0);
  const double T1 = 1 / f1, duration = periods * T1;
  Eigen::MatrixX3d tip(1, 3);
  tip << 0.4, 0, 0;
  const int samples = 400 * periods;  // the reference's history on T1/400
  const Eigen::VectorXd t_ref = Eigen::VectorXd::LinSpaced(samples + 1, 0.0, duration);
  std::vector<fem_reference::TransientStep> steps;
  if (o.quick)
    steps = {{2, 0, 12}, {2, 1, 12}};
  else
    steps = {{2, 1, kTransientModes}, {3, 1, kTransientModes}, {2, 2, kTransientModes}};
  const double tolerance = o.quick ? 0.2 : 2e-3;
  Progress progress("transient", 1 + static_cast<int>(resolutions.size() * names.size()));
  const fem_reference::ConvergedTransient ref =
      fem_reference::converged_transient(ref_problem, tip, t_ref, steps, tolerance);
  progress.step("reference, " + std::to_string(ref.history.dofs) + " DOFs");
  const Eigen::MatrixXd& u_ref = ref.history.u_at_points;
  const double T_ref = history_period(t_ref, u_ref.col(1));
  const double amp_ref = u_ref.col(1).maxCoeff() - u_ref.col(1).minCoeff();
  const double max_ref = u_ref.cwiseAbs().maxCoeff();

  CsvTable csv({"model", "mass", "resolution", "integrator", "dt", "steps", "period_error",
                "amplitude_error", "max_error", "energy_drift"});
  std::ostringstream md;
  md << "# Transient response\n\nThe cantilever of the modal study released from rest under "
        "gravity (-y, 9.81 m/s^2, rho = 1 kg/m^3) applied at t = 0, "
     << periods << " periods of the first mode (T1 = " << T1
     << " s); every model in its linear response. Tip corner (0.4, 0, 0). Reference: deal.II Q"
     << ref.history.degree << " r" << ref.history.refinements << " (" << ref.history.dofs
     << " DOFs), consistent mass, exact in time by mode acceleration on its "
     << ref.modes.omega2.size() << " lowest modes; converged to " << ref.final_change * 100
     << " % of max |u| in h and p, modal truncation " << ref.final_truncation * 100
     << " %. Errors in %: period of u_y, peak-to-peak amplitude of u_y, max-norm "
        "of the tip history against the reference's max |u|; energy drift: max |E(t) - E(0)| / "
        "max strain energy.\n\n| model | mass | resolution | integrator | period | amplitude | "
        "max | energy drift |\n|---|---|---|---|---|---|---|---|\n";
  nlohmann::json runs = nlohmann::json::array();
  const std::vector<mss::Integrator> integrators = {
      mss::Integrator::velocity_verlet, mss::Integrator::newmark, mss::Integrator::implicit_euler};
  for (const auto& res_n : resolutions) {
    const mesh::Problem p = transient_cantilever(res_n, E, nu);
    const std::string res = resolution_label(res_n);
    const int node = tip_node(p.mesh);
    for (const auto& m : names) {
      const models::ModelEntry& e = registry::model_registry().at(m);
      if (!models::accepts(e, p.mesh)) continue;
      for (models::MassKind mass : e.masses)
        for (mss::Integrator integ : integrators) {
          if (mass == models::MassKind::consistent && integ != mss::Integrator::newmark) continue;
          models::TransientRequest q;
          q.mass = mass;
          q.integrator = integ;
          q.dt = integ == mss::Integrator::velocity_verlet ? 0.0 : T1 / 200;
          q.duration = duration;
          q.nodes = {node};
          nlohmann::json run = {{"model", m},
                                {"mass", models::to_string(mass)},
                                {"resolution", res},
                                {"integrator", integrator_name(integ)}};
          models::TransientRun r;
          const auto t0 = std::chrono::steady_clock::now();
          try {
            r = registry::model_registry().transient(m, p, settings, q);
          } catch (const InputError& ex) {
            run["note"] = std::string("refused: ") + ex.what();
          } catch (const SolverError& ex) {
            run["note"] = std::string("solver failed: ") + ex.what();
          }
          run["seconds"] =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
          if (r.time.size() == 0) {
            runs.push_back(run);
            continue;
          }
          const Eigen::MatrixXd r_at = fem_reference::mode_acceleration_history(ref.modes, r.time);
          const double period_error = (history_period(r.time, r.u.col(1)) - T_ref) / T_ref;
          const double amplitude_error =
              (r.u.col(1).maxCoeff() - r.u.col(1).minCoeff()) / amp_ref - 1;
          const double max_error = (r.u - r_at).cwiseAbs().maxCoeff() / max_ref;
          const double w_max = r.strain.cwiseAbs().maxCoeff();
          const double drift =
              (r.energy.array() - r.energy(0)).abs().maxCoeff() / (w_max > 0 ? w_max : 1.0);
          const long long n_steps = r.time.size() - 1;
          csv.add({m, models::to_string(mass), res, integrator_name(integ), r.dt, n_steps,
                   period_error, amplitude_error, max_error, drift});
          char line[256];
          std::snprintf(line, sizeof line, "| %s | %s | %s | %s | %+.2f | %+.2f | %.2f | %.2e |\n",
                        m.c_str(), models::to_string(mass).c_str(), res.c_str(),
                        integrator_name(integ), 100 * period_error, 100 * amplitude_error,
                        100 * max_error, drift);
          md << line;
          run["dt"] = r.dt;
          run["steps"] = n_steps;
          run["period_error"] = period_error;
          run["amplitude_error"] = amplitude_error;
          run["max_error"] = max_error;
          run["energy_drift"] = drift;
          run["solver"] = r.info;
          runs.push_back(run);
          if (o.node_files) {
            CsvTable h({"t", "ux", "uy", "uz", "ux_ref", "uy_ref", "uz_ref"});
            for (Eigen::Index k = 0; k < r.time.size(); ++k)
              h.add({r.time(k), r.u(k, 0), r.u(k, 1), r.u(k, 2), r_at(k, 0), r_at(k, 1), r_at(k, 2)});
            const std::string stem = m + (e.masses.size() > 1 ? "-" + models::to_string(mass) : "");
            h.write(o.out + "/transient_" + stem + "_" + res + "_" + integrator_name(integ) + ".csv");
          }
        }
      progress.step(m + " " + res);
    }
  }
  csv.write(o.out + "/transient.csv");
  CsvTable ref_csv({"t", "ux", "uy", "uz"});
  for (Eigen::Index k = 0; k < t_ref.size(); ++k)
    ref_csv.add({t_ref(k), u_ref(k, 0), u_ref(k, 1), u_ref(k, 2)});
  ref_csv.write(o.out + "/transient_reference.csv");
  write_atomically(o.out + "/transient.md", [&](std::ostream& os) {
    os << md.str() << "\nReference convergence:\n\n```\n" << ref.table_text() << "```\n";
  });
  nlohmann::json j = run_record("transient");
  j["options"] = options_json(o);
  j["inputs"] = {{"geometry", "box [0,0.4]x[0,0.1]x[0,0.1] m"},
                 {"boundary", "x=0 clamped"},
                 {"load", "gravity -y 9.81 m/s^2 applied at t = 0 (dead load), from rest"},
                 {"material", {{"E", E}, {"nu", nu}, {"rho", 1.0}}},
                 {"response", "linear (rest tangent)"},
                 {"first_frequency_hz", f1},
                 {"duration_s", duration},
                 {"implicit_dt_s", T1 / 200},
                 {"explicit_dt", "0.9 x the Gershgorin stable step"},
                 {"tip", {0.4, 0, 0}},
                 {"corrective", mss::to_string(settings.rule)},
                 {"mc_base", o.mc_base},
                 {"models", names}};
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : ref.table)
    table.push_back({{"degree", row.step.degree},
                     {"refinements", row.step.refinements},
                     {"modes", row.step.modes},
                     {"highest_frequency_hz", row.highest_hz},
                     {"dofs", row.dofs},
                     {"change", row.change},
                     {"truncation", row.truncation},
                     {"seconds", row.seconds}});
  j["reference"] = {{"degree", ref.history.degree},
                    {"refinements", ref.history.refinements},
                    {"coarse_mesh", resolution_label(coarse)},
                    {"dofs", ref.history.dofs},
                    {"method", "mode acceleration (exact in time), consistent mass"},
                    {"modes", ref.modes.omega2.size()},
                    {"period_s", T_ref},
                    {"tolerance", tolerance},
                    {"converged", ref.converged},
                    {"final_change", ref.final_change},
                    {"final_truncation", ref.final_truncation},
                    {"convergence", table}};
  j["runs"] = runs;
  write_json(o.out + "/transient.json", j);
}

}  // namespace mssfem::experiments
