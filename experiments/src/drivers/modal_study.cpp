// The modal study (modal.hpp): every model's natural modes on the cantilever against a
// converged deal.II modal reference.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/solvers/modal.hpp"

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
                             const models::ModelSettings& s, models::MassKind mass,
                             double f_band) {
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

}  // namespace

void run_modal(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  const CantileverStudyInputs in = cantilever_study_inputs(o);
  const double E = in.E, nu = in.nu;
  const models::ModelSettings& settings = in.settings;
  const std::vector<std::string>& names = in.models;
  const std::vector<mesh::Resolution>& resolutions = in.resolutions;

  // Reference: every resolution's nodes sampled at once.
  std::vector<mesh::Problem> problems;
  std::vector<Eigen::Index> offsets;
  Eigen::Index total = 0;
  for (const auto& r : resolutions) {
    problems.push_back(modal_cantilever(r, E, nu));
    offsets.push_back(total);
    total += problems.back().mesh.num_nodes();
  }
  Eigen::MatrixX3d points(total, 3);
  for (size_t i = 0; i < problems.size(); ++i)
    points.middleRows(offsets[i], problems[i].mesh.num_nodes()) = problems[i].mesh.nodes;
  fem_reference::ConvergenceOptions co;
  co.steps = o.quick ? std::vector<fem_reference::RefinementStep>{{2, 0}, {2, 1}}
                     : std::vector<fem_reference::RefinementStep>{{2, 0}, {2, 1}, {3, 1}, {2, 2}, {3, 2}};
  co.tolerance = o.quick ? 1e-1 : 5e-4;
  co.max_dofs = o.reference_max_dofs;
  const mesh::Resolution coarse = o.quick ? mesh::Resolution{4, 1, 1} : mesh::Resolution{8, 2, 2};
  Progress progress("modal", 1 + static_cast<int>(resolutions.size() * names.size()));
  const fem_reference::ConvergedModes ref =
      fem_reference::converged_modes(modal_cantilever(coarse, E, nu), kReferenceModes, points, co);
  progress.step("reference Q" + std::to_string(ref.modes.degree) + " r" +
                std::to_string(ref.modes.refinements) + ", " + std::to_string(ref.modes.dofs) +
                " DOFs");
  const Eigen::VectorXd& f_ref = ref.modes.frequency_hz;
  const double f_band = f_ref(kReferenceModes - 1);
  const std::vector<std::pair<int, int>> clusters = degenerate_clusters(f_ref);

  CsvTable csv({"model", "mass", "resolution", "mode", "frequency_hz", "frequency_ref_hz",
                "frequency_error", "mac", "ref_mode", "family"});
  CsvTable ref_csv({"mode", "frequency_hz", "family"});
  // Families of the reference modes, named on the finest resolution's nodes.
  const size_t finest = problems.size() - 1;
  Eigen::MatrixXd ref_finest = reference_at(ref.modes, offsets[finest], problems[finest].mesh.num_nodes());
  align_degenerate_modes(f_ref, ref_finest);
  std::vector<std::string> families;
  for (int j = 0; j < kReferenceModes; ++j) {
    families.push_back(mode_family(problems[finest].mesh, ref_finest.col(j)));
    ref_csv.add({static_cast<long long>(j + 1), f_ref(j), families.back()});
  }

  std::ostringstream md;
  md << "# Modal analysis\n\nThe cantilever 0.4 x 0.1 x 0.1 m, x = 0 clamped, E = " << E
     << " Pa, nu = " << nu << ", rho = 1 kg/m^3. Reference: deal.II Q" << ref.modes.degree
     << " r" << ref.modes.refinements << " (" << ref.modes.dofs
     << " DOFs, consistent mass), its 12 lowest frequencies converged to "
     << (ref.final_change * 100) << " %.\n\n| mode | family | f (Hz) |\n|---|---|---|\n";
  for (int j = 0; j < kReferenceModes; ++j)
    md << "| " << j + 1 << " | " << families[static_cast<size_t>(j)] << " | " << f_ref(j) << " |\n";
  md << "\nFrequency error (%) of the model mode of highest MAC with each of the 6 lowest "
        "reference modes (MAC in brackets); spurious: model modes below the 12th reference "
        "frequency that match no reference mode (MAC < 0.5), by field.\n\n"
        "| model | mass | resolution | spurious | 1 | 2 | 3 | 4 | 5 | 6 |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n";

  nlohmann::json runs = nlohmann::json::array();
  for (size_t ri = 0; ri < resolutions.size(); ++ri) {
    const mesh::Problem& p = problems[ri];
    const std::string res = resolution_label(resolutions[ri]);
    Eigen::MatrixXd R = reference_at(ref.modes, offsets[ri], p.mesh.num_nodes());
    align_degenerate_modes(f_ref, R);
    for (const auto& m : names) {
      const models::ModelEntry& e = registry::model_registry().at(m);
      for (models::MassKind mass : e.masses) {
        nlohmann::json run = {{"model", m}, {"mass", models::to_string(mass)}, {"resolution", res}};
        if (!models::accepts(e, p.mesh)) continue;
        models::ModalRun r;
        const auto t0 = std::chrono::steady_clock::now();
        try {
          r = model_modes(m, p, settings, mass, f_band);
        } catch (const InputError& ex) {
          run["note"] = std::string("refused: ") + ex.what();
        } catch (const SolverError& ex) {
          run["note"] = std::string("solver failed: ") + ex.what();
        }
        run["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (r.frequency_hz.size() == 0) {
          md << "| " << m << " | " << models::to_string(mass) << " | " << res << " | "
             << run["note"].get<std::string>().substr(0, 40) << " | | | | | | |\n";
          runs.push_back(run);
          continue;
        }
        align_degenerate_modes(r.frequency_hz, r.shapes);
        std::map<std::string, int> spurious;
        std::vector<ModeMatch> best_of_ref(kReferenceModes);  // best model mode per ref mode
        std::vector<int> model_of_ref(kReferenceModes, -1);
        // A zero-energy mechanism (omega^2 < 1e-8 omega_1^2: round-off of a singular tangent)
        // is spurious whatever it resembles.
        const double zero_hz = 1e-4 * f_ref(0);
        const std::vector<ModeMatch> matches =
            match_modes(r.frequency_hz, r.shapes, R, clusters, zero_hz);
        for (Eigen::Index i = 0; i < r.frequency_hz.size(); ++i) {
          const double f = r.frequency_hz(i);
          const ModeMatch& mm = matches[static_cast<size_t>(i)];
          if (mm.ref_mode > 0) {
            const size_t j = static_cast<size_t>(mm.ref_mode - 1);
            if (mm.mac > best_of_ref[j].mac) {
              best_of_ref[j] = mm;
              model_of_ref[j] = static_cast<int>(i);
            }
            const double fr = f_ref(mm.ref_mode - 1);
            csv.add({m, models::to_string(mass), res, static_cast<long long>(i + 1), f, fr,
                     (f - fr) / fr, mm.mac, static_cast<long long>(mm.ref_mode), families[j]});
          } else if (f < f_band) {
            const std::string field =
                (f < zero_hz ? "zero-" : "") + spurious_field(p.mesh, r.shapes.col(i));
            ++spurious[field];
            csv.add({m, models::to_string(mass), res, static_cast<long long>(i + 1), f,
                     std::string(), std::string(), mm.mac, 0LL, "spurious-" + field});
          }
        }
        int n_spurious = 0;
        std::string spurious_text;
        for (const auto& [field, count] : spurious) {
          n_spurious += count;
          spurious_text += (spurious_text.empty() ? " (" : ", ") + std::to_string(count) + " " + field;
        }
        if (!spurious_text.empty()) spurious_text += ")";
        md << "| " << m << " | " << models::to_string(mass) << " | " << res << " | " << n_spurious
           << spurious_text << " |";
        nlohmann::json errors = nlohmann::json::array();
        for (int j = 0; j < 6; ++j) {
          const int i = model_of_ref[static_cast<size_t>(j)];
          const double mac = best_of_ref[static_cast<size_t>(j)].mac;
          if (i < 0) {
            md << " |";
            continue;
          }
          const double err = (r.frequency_hz(i) - f_ref(j)) / f_ref(j);
          char cell[64];
          std::snprintf(cell, sizeof cell, " %s (%.2f) |", percent(err).c_str(), mac);
          md << cell;
          errors.push_back({{"ref_mode", j + 1}, {"model_mode", i + 1}, {"error", err}, {"mac", mac}});
        }
        md << "\n";
        run["modes_computed"] = r.frequency_hz.size();
        run["spurious"] = spurious;
        run["lowest_six"] = errors;
        run["solver"] = r.info;
        runs.push_back(run);
        if (o.node_files) {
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
          const std::string stem = m + (e.masses.size() > 1 ? "-" + models::to_string(mass) : "");
          mesh::write_vtu(o.out + "/modal_" + stem + "_" + res + ".vtu", p.mesh, fields);
        }
      }
      progress.step(m + " " + res);
    }
  }

  csv.write(o.out + "/modal.csv");
  ref_csv.write(o.out + "/modal_reference.csv");
  write_atomically(o.out + "/modal.md", [&](std::ostream& os) {
    os << md.str() << "\nReference convergence:\n\n```\n" << ref.table_text() << "```\n";
  });
  nlohmann::json j = run_record("modal");
  j["options"] = options_json(o);
  j["inputs"] = {{"geometry", "box [0,0.4]x[0,0.1]x[0,0.1] m"},
                 {"boundary", "x=0 clamped"},
                 {"material", {{"E", E}, {"nu", nu}, {"rho", 1.0}}},
                 {"corrective", mss::to_string(settings.rule)},
                 {"mc_base", o.mc_base},
                 {"models", names},
                 {"reference_modes", kReferenceModes},
                 {"min_mac", kMinMac},
                 {"reference_tolerance", co.tolerance}};
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : ref.table)
    table.push_back({{"degree", row.degree},
                     {"refinements", row.refinements},
                     {"dofs", row.dofs},
                     {"change", row.change},
                     {"seconds", row.seconds},
                     {"frequency_hz", std::vector<double>(row.frequency_hz.data(),
                                                          row.frequency_hz.data() + row.frequency_hz.size())}});
  j["reference"] = {{"degree", ref.modes.degree},
                    {"refinements", ref.modes.refinements},
                    {"coarse_mesh", resolution_label(coarse)},
                    {"dofs", ref.modes.dofs},
                    {"solver", ref.modes.solver},
                    {"converged", ref.converged},
                    {"final_change", ref.final_change},
                    {"families", families},
                    {"convergence", table}};
  j["runs"] = runs;
  write_json(o.out + "/modal.json", j);
}

}  // namespace mssfem::experiments
