#pragma once
// The studies: one table of entries (name, one-line description, flags, run) that the command
// line, `reproduce`, Python and the docs read, and the phases a study runs in. A new study is one
// driver and one entry in study_table.cpp.
#include <chrono>
#include <functional>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/experiments/drivers/studies.hpp"

namespace mssfem::experiments {

struct StudyEntry {
  std::string name;         ///< the command: `mssfem <name>`
  std::string description;  ///< one line (--help)
  bool reproduce = true;    ///< run by `mssfem reproduce`, in the table's order
  /// Takes --distributed (under mpirun): the spring models that assemble brick by brick are
  /// solved on deal.II's distributed mesh.
  bool distributed = false;
  /// Compares several corrective rules (--corrective a,b,...; CommonOptions::rules); the other
  /// studies run one.
  bool compares_rules = false;
  bool parameter_file = false;  ///< reads CommonOptions::parameter_file (`run`)
  /// Writes the study's files into the options' `out`. Throws InputError / SolverError.
  std::function<void(const CommonOptions&)> run;
};

/// Every study, `run` last (`reproduce` runs the others in this order).
const std::vector<StudyEntry>& study_table();
/// The entry of that name, or null.
const StudyEntry* find_study(const std::string& name);

/// Every study of the table marked `reproduce`, each as a result set of `o.out`. A study whose
/// `<study>.json` (written last, atomically) records the same options and the same clean commit,
/// with every file as recorded, is skipped unless `force`.
void run_reproduce(const CommonOptions& o, bool force = false);

/// One named phase of a study: a function of the study's state.
template <class State>
struct Phase {
  const char* name;
  void (*run)(State&);
};

/// Runs a study's phases in order (inputs -> validate -> references -> model runs -> write). The
/// wall time of each is added to state.phase_seconds (a JSON object, by phase name) before the
/// next one starts, so a last `write` phase can record the others'.
template <class State>
void run_phases(State& state, std::initializer_list<Phase<State>> phases) {
  for (const Phase<State>& p : phases) {
    const auto t0 = std::chrono::steady_clock::now();
    p.run(state);
    state.phase_seconds[p.name] =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

}  // namespace mssfem::experiments
