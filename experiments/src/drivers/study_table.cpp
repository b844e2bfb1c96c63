// The table of studies (study_table.hpp), `reproduce` and the options record every study keeps.
#include "mssfem/experiments/drivers/study_table.hpp"

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/experiments/drivers/transient.hpp"
#include "mssfem/experiments/drivers/verification.hpp"
#include "mssfem/experiments/results/result_set.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

/// An entry; `compares_rules` and `distributed` as StudyEntry's flags.
StudyEntry study(const char* name, const char* description,
                 std::function<void(const CommonOptions&)> run, bool compares_rules = false,
                 bool distributed = false) {
  StudyEntry e;
  e.name = name;
  e.description = description;
  e.compares_rules = compares_rules;
  e.distributed = distributed;
  e.run = std::move(run);
  return e;
}

/// A structural study of the paper: its spec solved by run_structural, on several MPI ranks too.
StudyEntry structural(const char* name, const char* description,
                      StructuralSpec (*spec)(const CommonOptions&)) {
  return study(
      name, description, [spec](const CommonOptions& o) { run_structural(spec(o), o); }, false,
      true);
}

/// A single-element study of the paper, comparing Baudet's corrective rules.
StudyEntry element(const char* name, const char* description, void (*run)(const CommonOptions&)) {
  return study(name, description, run, true);
}

StudyEntry parameter_file_study() {
  StudyEntry e;
  e.name = "run";
  e.description = "A user's own structural study from a deal.II parameter file";
  e.reproduce = false;
  e.distributed = true;
  e.parameter_file = true;
  e.run = [](const CommonOptions& o) { run_parameter_file(o.parameter_file, o); };
  return e;
}

/// Same commit (clean), same options, and every file of the set as its record lists it; else
/// false with *why set when the record exists but a file does not match.
bool up_to_date(const std::string& json_path, const CommonOptions& o, std::string* why) {
  const std::string commit = commit_id();
  if (commit.find("dirty") != std::string::npos || commit == "unknown") return false;
  std::ifstream f(json_path);
  if (!f) return false;
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || j.value("commit", "") != commit || !j.contains("options") ||
      j["options"] != options_json(o))
    return false;
  return result_set_intact(json_path, why);
}

}  // namespace

const std::vector<StudyEntry>& study_table() {
  static const std::vector<StudyEntry> table = {
      element("table1", "Van Gelder 2D test (Table 1) beside the Baudet 2D element", run_table1),
      element("tensile", "Single cube and block under force-controlled stretch to 20 % (Fig. 7, 8)",
              run_tensile),
      element("shear-element", "Single cube under imposed affine shear 0.5..10 deg (Fig. 10)",
              run_shear_element),
      structural("shear-beam", "0.1x0.1x0.3 m beam, base clamped, +x traction on top (Fig. 9)",
                 shear_beam_spec),
      structural("l-shape", "Extruded L, base clamped, +x traction on top (Fig. 11)", l_shape_spec),
      structural("cantilever", "0.4x0.1x0.1 m cantilever under gravity (Fig. 12)", cantilever_spec),
      study("poisson", "Every model for nu from 0 to 0.499 on the cantilever and the shear beam",
            run_poisson),
      study("verification",
            "Patch tests, manufactured-solution convergence orders, MacNeal-Harder and Cook's "
            "membrane for every model",
            run_verification),
      study("modal",
            "Natural frequencies, mode shapes (MAC) and spurious modes of every model on the "
            "cantilever against a converged deal.II modal reference",
            run_modal),
      study("transient",
            "The cantilever released under sudden gravity: every model's tip history, three "
            "integrators, against a converged FEM reference exact in time (mode acceleration)",
            run_transient),
      parameter_file_study(),
  };
  return table;
}

const StudyEntry* find_study(const std::string& name) {
  for (const StudyEntry& e : study_table())
    if (e.name == name) return &e;
  return nullptr;
}

nlohmann::json options_json(const CommonOptions& o) {
  std::vector<std::string> res, rules;
  for (const auto& r : o.resolutions)
    res.push_back(std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]));
  for (const auto r : o.rules) rules.emplace_back(mss::kCorrectiveRules.name(r));
  nlohmann::json j = {
      {"models", o.models},
      {"model_options", o.model_settings.json(registry::model_registry().options())},
      {"corrective_rules", rules},
      {"resolutions", res},
      {"quick", o.quick},
      {"all", o.all},
      {"node_files", o.node_files},
      {"large_load", o.large_load},
      {"reference_tolerance", o.reference_tolerance},
      {"reference_max_dofs", o.reference_max_dofs}};
  j["E"] = o.E ? nlohmann::json(*o.E) : nlohmann::json(nullptr);
  j["nu"] = o.nu ? nlohmann::json(*o.nu) : nlohmann::json(nullptr);
  if (o.distributed) j["distributed"] = true;  // absent for serial runs (older records match)
  if (!o.parameter_file.empty()) j["parameter_file"] = o.parameter_file;
  return j;
}

void run_reproduce(const CommonOptions& o, bool force) {
  for (const StudyEntry& study : study_table()) {
    if (!study.reproduce) continue;
    std::string why;
    if (!force && up_to_date(o.out + "/" + study.name + ".json", o, &why)) {
      std::fprintf(stderr,
                   "reproduce: %s is up to date (same options and commit, every file as "
                   "recorded), skipped\n",
                   study.name.c_str());
      continue;
    }
    if (!why.empty())
      std::fprintf(stderr, "reproduce: rerunning %s: %s\n", study.name.c_str(), why.c_str());
    write_result_set(o.out, study.name, [&](const std::string& staging) {  // under the lock
      CommonOptions staged = o;
      staged.out = staging;
      study.run(staged);
    });
  }
}

}  // namespace mssfem::experiments
