// The modal study (modal.hpp): every model's natural modes on the cantilever against a
// converged deal.II modal reference.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/experiments/drivers/study_table.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/solvers/modal.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

// The reference's shapes at one mesh's nodes: rows [offset, offset + N) of every sampled mode.
Eigen::MatrixXd reference_at(const fem_reference::FemModes& ref, Eigen::Index offset, int nodes) {
  Eigen::MatrixXd s(3 * nodes, static_cast<Eigen::Index>(ref.shapes_at_points.size()));
  for (size_t j = 0; j < ref.shapes_at_points.size(); ++j)
    for (int n = 0; n < nodes; ++n)
      s.block<3, 1>(3 * n, static_cast<Eigen::Index>(j)) =
          ref.shapes_at_points[j].row(offset + n).transpose();
  return s;
}

// A model's modes: enough that the highest lies above the reference band (spurious modes below
// it are all found), at most every free DOF.
models::ModalRun model_modes(const std::string& m, const mesh::Problem& p,
                             const models::ModelSettings& s, models::MassKind mass, double f_band) {
  const int free_dofs = 3 * p.mesh.num_nodes() - static_cast<int>(mesh::dirichlet_dofs(p).size());
  int k = std::min(2 * kReferenceModes, free_dofs);
  for (;;) {
    models::ModalRun r = registry::model_registry().modal(m, p, s, mass, k);
    if (r.frequency_hz(k - 1) > f_band || k == free_dofs) return r;
    k = std::min(2 * k, free_dofs);
  }
}

std::string percent(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%+.2f", 100 * v);
  return b;
}

// ---- The study's state and its phases ------------------------------------------------------

struct ModalStudy {
  explicit ModalStudy(const CommonOptions& options) : o(options) {}
  const CommonOptions& o;
  CantileverStudyInputs in;
  std::vector<mesh::Problem> problems;  ///< one per resolution
  std::vector<Eigen::Index> offsets;    ///< each problem's first row in `points`
  Eigen::MatrixX3d points;              ///< every resolution's nodes, sampled at once
  std::unique_ptr<Progress> progress;
  fem_reference::ConvergenceOptions co;
  mesh::Resolution coarse;
  fem_reference::ConvergedModes ref;
  double f_band = 0;  ///< the highest reference frequency, Hz
  std::vector<std::pair<int, int>> clusters;
  std::vector<std::string> families;  ///< of the reference modes
  CsvTable csv{{"model", "mass", "resolution", "mode", "frequency_hz", "frequency_ref_hz",
                "frequency_error", "mac", "ref_mode", "family"}};
  CsvTable ref_csv{{"mode", "frequency_hz", "family"}};
  std::ostringstream md;
  nlohmann::json runs = nlohmann::json::array();
  nlohmann::json phase_seconds = nlohmann::json::object();
};

void inputs(ModalStudy& st) {
  std::filesystem::create_directories(st.o.out);
  st.in = cantilever_study_inputs(st.o);
  Eigen::Index total = 0;
  for (const auto& r : st.in.resolutions) {
    st.problems.push_back(modal_cantilever(r, st.in.E, st.in.nu));
    st.offsets.push_back(total);
    total += st.problems.back().mesh.num_nodes();
  }
  st.points.resize(total, 3);
  for (size_t i = 0; i < st.problems.size(); ++i)
    st.points.middleRows(st.offsets[i], st.problems[i].mesh.num_nodes()) =
        st.problems[i].mesh.nodes;
}

void reference(ModalStudy& st) {
  const bool quick = st.o.quick;
  st.co.steps =
      quick ? std::vector<fem_reference::RefinementStep>{{2, 0}, {2, 1}}
            : std::vector<fem_reference::RefinementStep>{{2, 0}, {2, 1}, {3, 1}, {2, 2}, {3, 2}};
  st.co.tolerance = quick ? 1e-1 : 5e-4;
  st.co.max_dofs = st.o.reference_max_dofs;
  st.coarse = quick ? mesh::Resolution{4, 1, 1} : mesh::Resolution{8, 2, 2};
  st.progress = std::make_unique<Progress>(
      "modal", 1 + static_cast<int>(st.in.resolutions.size() * st.in.models.size()));
  st.ref = fem_reference::converged_modes(modal_cantilever(st.coarse, st.in.E, st.in.nu),
                                          kReferenceModes, st.points, st.co);
  st.progress->step("reference Q" + std::to_string(st.ref.modes.degree) + " r" +
                    std::to_string(st.ref.modes.refinements) + ", " +
                    std::to_string(st.ref.modes.dofs) + " DOFs");
  const Eigen::VectorXd& f_ref = st.ref.modes.frequency_hz;
  st.f_band = f_ref(kReferenceModes - 1);
  st.clusters = degenerate_clusters(f_ref);
}

// The families of the reference modes, named on the finest resolution's nodes; the report's head.
void families(ModalStudy& st) {
  const Eigen::VectorXd& f_ref = st.ref.modes.frequency_hz;
  const size_t finest = st.problems.size() - 1;
  Eigen::MatrixXd ref_finest =
      reference_at(st.ref.modes, st.offsets[finest], st.problems[finest].mesh.num_nodes());
  align_degenerate_modes(f_ref, ref_finest);
  for (int j = 0; j < kReferenceModes; ++j) {
    st.families.push_back(mode_family(st.problems[finest].mesh, ref_finest.col(j)));
    st.ref_csv.add({static_cast<long long>(j + 1), f_ref(j), st.families.back()});
  }
  auto& md = st.md;
  md << "# Modal analysis\n\nThe cantilever 0.4 x 0.1 x 0.1 m, x = 0 clamped, E = " << st.in.E
     << " Pa, nu = " << st.in.nu << ", rho = 1 kg/m^3. Reference: deal.II Q" << st.ref.modes.degree
     << " r" << st.ref.modes.refinements << " (" << st.ref.modes.dofs
     << " DOFs, consistent mass), its 12 lowest frequencies converged to "
     << (st.ref.final_change * 100) << " %.\n\n| mode | family | f (Hz) |\n|---|---|---|\n";
  for (int j = 0; j < kReferenceModes; ++j)
    md << "| " << j + 1 << " | " << st.families[static_cast<size_t>(j)] << " | " << f_ref(j)
       << " |\n";
  md << "\nFrequency error (%) of the model mode of highest MAC with each of the 6 lowest "
        "reference modes (MAC in brackets); spurious: model modes below the 12th reference "
        "frequency that match no reference mode (MAC < 0.5), by field.\n\n"
        "| model | mass | resolution | spurious | 1 | 2 | 3 | 4 | 5 | 6 |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";
}

/// Every model mode matched to the reference: csv rows, spurious counts by field, and for each
/// of the 6 lowest reference modes the model mode of highest MAC (-1: none).
struct Matched {
  std::map<std::string, int> spurious;
  std::vector<ModeMatch> best_of_ref = std::vector<ModeMatch>(kReferenceModes);
  std::vector<int> model_of_ref = std::vector<int>(kReferenceModes, -1);
};

Matched match(ModalStudy& st, const std::string& m, models::MassKind mass, const std::string& res,
              const mesh::Problem& p, const models::ModalRun& r, const Eigen::MatrixXd& R) {
  const Eigen::VectorXd& f_ref = st.ref.modes.frequency_hz;
  Matched out;
  // A zero-energy mechanism (omega^2 < 1e-8 omega_1^2: round-off of a singular tangent) is
  // spurious whatever it resembles.
  const double zero_hz = 1e-4 * f_ref(0);
  const std::vector<ModeMatch> matches =
      match_modes(r.frequency_hz, r.shapes, R, st.clusters, zero_hz);
  for (Eigen::Index i = 0; i < r.frequency_hz.size(); ++i) {
    const double f = r.frequency_hz(i);
    const ModeMatch& mm = matches[static_cast<size_t>(i)];
    if (mm.ref_mode > 0) {
      const size_t j = static_cast<size_t>(mm.ref_mode - 1);
      if (mm.mac > out.best_of_ref[j].mac) {
        out.best_of_ref[j] = mm;
        out.model_of_ref[j] = static_cast<int>(i);
      }
      const double fr = f_ref(mm.ref_mode - 1);
      st.csv.add({m, models::to_string(mass), res, static_cast<long long>(i + 1), f, fr,
                  (f - fr) / fr, mm.mac, static_cast<long long>(mm.ref_mode), st.families[j]});
    } else if (f < st.f_band) {
      const std::string field =
          (f < zero_hz ? "zero-" : "") + spurious_field(p.mesh, r.shapes.col(i));
      ++out.spurious[field];
      st.csv.add({m, models::to_string(mass), res, static_cast<long long>(i + 1), f, std::string(),
                  std::string(), mm.mac, 0LL, "spurious-" + field});
    }
  }
  return out;
}

// The report's row of one run and its record's errors.
void report(ModalStudy& st, const std::string& m, models::MassKind mass, const std::string& res,
            const models::ModalRun& r, const Matched& mt, nlohmann::json& run) {
  const Eigen::VectorXd& f_ref = st.ref.modes.frequency_hz;
  int n_spurious = 0;
  std::string spurious_text;
  for (const auto& [field, count] : mt.spurious) {
    n_spurious += count;
    spurious_text += (spurious_text.empty() ? " (" : ", ") + std::to_string(count) + " " + field;
  }
  if (!spurious_text.empty()) spurious_text += ")";
  st.md << "| " << m << " | " << models::to_string(mass) << " | " << res << " | " << n_spurious
        << spurious_text << " |";
  nlohmann::json errors = nlohmann::json::array();
  for (int j = 0; j < 6; ++j) {
    const int i = mt.model_of_ref[static_cast<size_t>(j)];
    const double mac = mt.best_of_ref[static_cast<size_t>(j)].mac;
    if (i < 0) {
      st.md << " |";
      continue;
    }
    const double err = (r.frequency_hz(i) - f_ref(j)) / f_ref(j);
    char cell[64];
    std::snprintf(cell, sizeof cell, " %s (%.2f) |", percent(err).c_str(), mac);
    st.md << cell;
    errors.push_back({{"ref_mode", j + 1}, {"model_mode", i + 1}, {"error", err}, {"mac", mac}});
  }
  st.md << "\n";
  run["modes_computed"] = r.frequency_hz.size();
  run["spurious"] = mt.spurious;
  run["lowest_six"] = errors;
  run["solver"] = r.info;
}

// The model's and the reference's shapes at the model's nodes, for ParaView.
void write_shapes(const ModalStudy& st, const std::string& stem, const std::string& res,
                  const mesh::Problem& p, const models::ModalRun& r, const Eigen::MatrixXd& R) {
  mesh::Fields fields;
  const int show = static_cast<int>(std::min<Eigen::Index>(r.frequency_hz.size(), kReferenceModes));
  auto as_nodes = [&](const Eigen::VectorXd& v) {
    Eigen::MatrixXd f(p.mesh.num_nodes(), 3);
    for (int n = 0; n < p.mesh.num_nodes(); ++n) f.row(n) = v.segment<3>(3 * n).transpose();
    return f;
  };
  char name[64];
  for (int j = 0; j < show; ++j) {
    std::snprintf(name, sizeof name, "mode_%02d", j + 1);
    fields[name] = as_nodes(r.shapes.col(j));
  }
  for (int j = 0; j < kReferenceModes; ++j) {
    std::snprintf(name, sizeof name, "reference_mode_%02d", j + 1);
    fields[name] = as_nodes(R.col(j));
  }
  mesh::write_vtu(st.o.out + "/modal_" + stem + "_" + res + ".vtu", p.mesh, fields);
}

void run_one(ModalStudy& st, size_t ri, const std::string& m, models::MassKind mass,
             const Eigen::MatrixXd& R) {
  const mesh::Problem& p = st.problems[ri];
  const std::string res = resolution_label(st.in.resolutions[ri]);
  const models::ModelEntry& e = registry::model_registry().at(m);
  nlohmann::json run = {{"model", m}, {"mass", models::to_string(mass)}, {"resolution", res}};
  models::ModalRun r;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    r = model_modes(m, p, st.in.settings, mass, st.f_band);
  } catch (const InputError& ex) {
    run["note"] = std::string("refused: ") + ex.what();
  } catch (const SolverError& ex) {
    run["note"] = std::string("solver failed: ") + ex.what();
  }
  run["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (r.frequency_hz.size() == 0) {
    st.md << "| " << m << " | " << models::to_string(mass) << " | " << res << " | "
          << run["note"].get<std::string>().substr(0, 40) << " | | | | | | |\n";
    st.runs.push_back(run);
    return;
  }
  align_degenerate_modes(r.frequency_hz, r.shapes);
  report(st, m, mass, res, r, match(st, m, mass, res, p, r, R), run);
  st.runs.push_back(run);
  if (st.o.node_files)
    write_shapes(st, m + (e.masses.size() > 1 ? "-" + models::to_string(mass) : ""), res, p, r, R);
}

void model_runs(ModalStudy& st) {
  const Eigen::VectorXd& f_ref = st.ref.modes.frequency_hz;
  for (size_t ri = 0; ri < st.in.resolutions.size(); ++ri) {
    const mesh::Problem& p = st.problems[ri];
    Eigen::MatrixXd R = reference_at(st.ref.modes, st.offsets[ri], p.mesh.num_nodes());
    align_degenerate_modes(f_ref, R);
    for (const auto& m : st.in.models) {
      const models::ModelEntry& e = registry::model_registry().at(m);
      for (models::MassKind mass : e.masses)
        if (models::accepts(e, p.mesh)) run_one(st, ri, m, mass, R);
      st.progress->step(m + " " + resolution_label(st.in.resolutions[ri]));
    }
  }
}

nlohmann::json reference_json(const ModalStudy& st) {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : st.ref.table)
    table.push_back(
        {{"degree", row.degree},
         {"refinements", row.refinements},
         {"dofs", row.dofs},
         {"change", row.change},
         {"seconds", row.seconds},
         {"frequency_hz", std::vector<double>(row.frequency_hz.data(),
                                              row.frequency_hz.data() + row.frequency_hz.size())}});
  return {{"degree", st.ref.modes.degree},
          {"refinements", st.ref.modes.refinements},
          {"coarse_mesh", resolution_label(st.coarse)},
          {"dofs", st.ref.modes.dofs},
          {"solver", st.ref.modes.solver},
          {"converged", st.ref.converged},
          {"final_change", st.ref.final_change},
          {"families", st.families},
          {"convergence", table}};
}

void write(ModalStudy& st) {
  const std::string& out = st.o.out;
  st.csv.write(out + "/modal.csv");
  st.ref_csv.write(out + "/modal_reference.csv");
  write_atomically(out + "/modal.md", [&](std::ostream& os) {
    os << st.md.str() << "\nReference convergence:\n\n```\n" << st.ref.table_text() << "```\n";
  });
  nlohmann::json j = run_record("modal");
  j["options"] = options_json(st.o);
  j["inputs"] = {{"geometry", "box [0,0.4]x[0,0.1]x[0,0.1] m"},
                 {"boundary", "x=0 clamped"},
                 {"material", {{"E", st.in.E}, {"nu", st.in.nu}, {"rho", 1.0}}},
                 {"models", st.in.models},
                 {"reference_modes", kReferenceModes},
                 {"min_mac", kMinMac},
                 {"reference_tolerance", st.co.tolerance}};
  j["inputs"].update(st.in.settings.json(registry::model_registry().options()));
  j["reference"] = reference_json(st);
  j["runs"] = st.runs;
  j["phase_seconds"] = st.phase_seconds;
  write_json(out + "/modal.json", j);
}

}  // namespace

void run_modal(const CommonOptions& o) {
  ModalStudy st(o);
  run_phases(st, {{"inputs", inputs},
                  {"reference", reference},
                  {"families", families},
                  {"model runs", model_runs},
                  {"write", write}});
}

}  // namespace mssfem::experiments
