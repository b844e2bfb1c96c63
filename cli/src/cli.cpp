// The mssfem command line (cli/include/mssfem/cli/cli.hpp): every study of the study table,
// `reproduce`, `simulate`, `models` and `bench`. `mssfem --help` documents all commands and
// options. The studies' subcommands, the models' options and their keywords all come from the
// tables (experiments/drivers/study_table.hpp, the registry's option declarations).
#include "mssfem/cli/cli.hpp"

#include <mpi.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "mssfem/bench/bench.hpp"
#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/experiments/drivers/study_table.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/result_set.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/results/runtime_info.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/baudet_options.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::cli {
namespace {

using experiments::CommonOptions;
using experiments::StudyEntry;

/// A folder removed (with its contents) when the command ends; empty: none.
struct ScratchFolder {
  std::string path;
  ScratchFolder() = default;
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  ~ScratchFolder() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

/// What the command line gives, before it is typed (resolve()).
struct Args {
  CommonOptions o;
  std::vector<std::string> resolutions;
  std::map<std::string, std::vector<std::string>> model_options;  ///< by option name, as given
  bool no_node_files = false, no_large = false, quiet = false, print_parameters = false;
  bool force = false;  ///< reproduce
  std::string sim_out = "results/simulate";
  std::string sim_model;  ///< simulate --model (empty: the file's)
  bool sim_no_render = false;
  bench::BenchOptions bench;
};

std::string join(const std::vector<std::string>& v, const char* sep = ", ") {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : sep) + x;
  return s;
}

/// --<name> for every model option of the registry (comma-separated values; resolve() allows
/// several only for the rules an element study compares).
void add_model_options(CLI::App* app, Args& a, bool compares_rules) {
  for (const models::ModelOption& m : registry::model_registry().options()) {
    std::string help =
        m.help + ": " + m.admissible() + " (default " + m.text(m.default_value) + ")";
    if (compares_rules && m.name == models::corrective_option().name)
      help += "; comma-separated: the rules compared";
    CLI::Option* opt =
        app->add_option("--" + m.name, a.model_options[m.name], help)->delimiter(',');
    if (m.kind == models::ModelOption::Kind::choice) opt->check(CLI::IsMember(m.keyword_names()));
  }
}

void add_common(CLI::App* app, Args& a, bool compares_rules) {
  CommonOptions& o = a.o;
  app->add_option("--out", o.out, "Output directory")->capture_default_str();
  const auto names = registry::model_registry().names();
  app->add_option("--model", o.models,
                  "Models, comma-separated (default: every registered model; `mssfem models` "
                  "lists them): " +
                      join(names))
      ->delimiter(',')
      ->check(CLI::IsMember(names));
  app->add_option("--E", o.E, "Young's modulus, Pa (> 0)");
  app->add_option("--nu", o.nu, "Poisson's ratio (-1 < nu < 0.5)");
  add_model_options(app, a, compares_rules);
  app->add_option("--resolutions", a.resolutions,
                  "Resolutions NXxNYxNZ, comma-separated, coarsest first")
      ->delimiter(',');
  app->add_flag("--quick", o.quick, "Reduced parameter sets and resolutions (smoke tests)");
  app->add_flag("--all", o.all,
                "Extended parameter sets beyond reproduce's 30-minute budget (poisson: nu = "
                "0.499; large-load variants: the finite-strain reference refined up to the "
                "linear one's DOF cap)");
  app->add_flag("--no-node-files", a.no_node_files, "Skip per-node CSV/VTU files");
  app->add_flag("--no-large-load", a.no_large, "Skip the large-load (nonlinear) variant");
  app->add_option("--reference-tolerance", o.reference_tolerance,
                  "Converged-reference tolerance, fraction of max |u|")
      ->check(CLI::Range(1e-8, 0.5))
      ->capture_default_str();
  app->add_flag("--quiet", a.quiet, "No progress output");
}

void add_study(CLI::App& app, const StudyEntry& s, Args& a) {
  CLI::App* sub = app.add_subcommand(s.name, s.description);
  add_common(sub, a, s.compares_rules);
  if (s.parameter_file) {
    sub->add_option("file", a.o.parameter_file, "Parameter file (.prm)");
    sub->add_flag("--print-parameters", a.print_parameters,
                  "Print the annotated default parameters and exit");
  }
  if (s.distributed)
    sub->add_flag("--distributed", a.o.distributed,
                  "Solve the spring models that assemble brick by brick (baudet, vangelder) on "
                  "deal.II's distributed mesh over every MPI rank: mpirun -np N mssfem <study> "
                  "--distributed. The reference and the other models run on each rank; rank 0 "
                  "writes the results");
}

void add_simulate(CLI::App& app, Args& a) {
  CLI::App* sim = app.add_subcommand(
      "simulate",
      "A triangle surface voxelized into bricks, dragged in time: .pvd series and PNG frames");
  sim->add_option("file", a.o.parameter_file, "Parameter file (.prm)");
  sim->add_option("--out", a.sim_out, "Output directory (the run goes into <out>/<Name>/)")
      ->capture_default_str();
  const std::vector<std::string> models = experiments::simulate_models();
  sim->add_option(
         "--model", a.sim_model,
         "The model set in motion, instead of the file's Simulation/Model: " + join(models))
      ->check(CLI::IsMember(models));
  add_model_options(sim, a, false);
  sim->add_flag("--no-render", a.sim_no_render, "Skip the PNG frames and the contact sheet");
  sim->add_flag("--print-parameters", a.print_parameters,
                "Print the annotated default parameters and exit");
  sim->add_flag("--quiet", a.quiet, "No progress output");
}

void add_bench(CLI::App& app, Args& a) {
  CLI::App* bench = app.add_subcommand("bench", "Performance benchmarks: bench.csv, bench.md");
  bench::BenchOptions& bo = a.bench;
  bench->add_option("--out", bo.out, "Output directory")->capture_default_str();
  bench->add_flag("--quick", bo.quick, "Small meshes (smoke test)");
  bench
      ->add_option("--only", bo.only,
                   "Sections: explicit, static, dynamics, scaling, mss-mc, voxelize, realtime "
                   "(all by default), distributed (1 and 2 MPI ranks; only when named; about 15 "
                   "minutes on 2 cores, 13 of them at 1e6 bricks, see --max-bricks)")
      ->delimiter(',')
      ->check(CLI::IsMember({"explicit", "static", "dynamics", "scaling", "mss-mc", "voxelize",
                             "realtime", "distributed"}));
  bench
      ->add_option("--max-bricks", bo.max_scaling_bricks,
                   "Largest cube of the scaling and distributed sections, bricks")
      ->capture_default_str();
}

/// "table1, tensile and shear-element": the studies that compare several corrective rules.
std::string rule_comparing_studies() {
  std::vector<std::string> names;
  for (const StudyEntry& s : experiments::study_table())
    if (s.compares_rules) names.push_back(s.name);
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " and " : ", ") + names[i];
  return out;
}

/// The typed options of command `cmd` (a study, reproduce, simulate, ...): resolutions, the
/// material's range, the model options (several values only for the rules an element study
/// compares), the output folders.
void resolve(Args& a, const std::string& cmd) {
  CommonOptions& o = a.o;
  o.node_files = !a.no_node_files;
  o.large_load = !a.no_large;
  for (const auto& r : a.resolutions) o.resolutions.push_back(mesh::parse_resolution(r));
  if (o.nu && !(*o.nu > -1.0 && *o.nu < 0.5))
    throw InputError("--nu " + experiments::format_number(*o.nu) + ": must satisfy -1 < nu < 0.5");
  if (o.E && !(*o.E > 0.0 && std::isfinite(*o.E)))
    throw InputError("--E " + experiments::format_number(*o.E) + ": must be finite and > 0 Pa");
  const StudyEntry* study = experiments::find_study(cmd);
  const models::ModelOption& corrective = models::corrective_option();
  for (const models::ModelOption& m : registry::model_registry().options()) {
    const std::vector<std::string>& given = a.model_options[m.name];
    if (given.empty()) continue;
    if (given.size() > 1 && !(m.name == corrective.name && study && study->compares_rules))
      throw InputError("--" + m.name + " " + join(given, ",") + ": `mssfem " + cmd + "` runs one " +
                       (m.name == corrective.name ? std::string("corrective rule") : "value") +
                       " (only " + rule_comparing_studies() + " compare several)");
    o.model_settings.set_text(m, given.front());
    if (m.name == corrective.name)
      for (const auto& g : given) o.rules.push_back(mss::kCorrectiveRules.parse(g));
  }
  // `--out --quiet` hands the next option to --out as its value.
  for (const std::string* dir : {&o.out, &a.sim_out, &a.bench.out})
    if (dir->empty() || dir->front() == '-')
      throw InputError("--out '" + *dir + "': " +
                       (dir->empty() ? std::string("must name a folder")
                                     : "looks like an option, not a folder (write ./" + *dir +
                                           " for a folder of that name)"));
}

/// Runs the parsed command under its output folder's lock.
void run_command(Args& a, const std::string& cmd) {
  CommonOptions& o = a.o;
  // One command per output folder at a time; each study's files are published together.
  const std::string& out = cmd == "simulate" ? a.sim_out : cmd == "bench" ? a.bench.out : o.out;
  const experiments::OutputLock lock(out);
  if (const StudyEntry* study = experiments::find_study(cmd)) {
    experiments::write_result_set(o.out, cmd, [&](const std::string& staging) {
      CommonOptions staged = o;
      staged.out = staging;
      study->run(staged);
    });
  } else if (cmd == "bench") {
    bench::run_bench(a.bench);  // two files, each written atomically, under the lock
  } else if (cmd == "reproduce") {
    experiments::run_reproduce(o, a.force);  // a result set per study
  } else if (cmd == "simulate") {
    if (o.parameter_file.empty())
      throw InputError("simulate: a parameter file is required (see --print-parameters)");
    experiments::SimulateSpec spec = experiments::read_simulate_parameters(o.parameter_file);
    if (a.sim_no_render) spec.render = false;
    // The command line's model and model options override the file's.
    if (!a.sim_model.empty()) spec.model = a.sim_model;
    for (const models::ModelOption& m : registry::model_registry().options())
      if (o.model_settings.is_set(m)) spec.settings.set(m, o.model_settings.value(m));
    experiments::write_result_set(a.sim_out, "simulate", [&](const std::string& staging) {
      experiments::run_simulation(spec, staging);
    });
  }
}

/// The commands that print and exit; true when `cmd` was one of them.
bool print_only(const Args& a, const std::string& cmd) {
  if (cmd == "models") {
    std::fputs(registry::models_table().c_str(), stdout);
    return true;
  }
  if (cmd == "run" && a.print_parameters) {
    experiments::print_default_parameters();
    return true;
  }
  if (cmd == "simulate" && a.print_parameters) {
    experiments::print_simulate_parameters();
    return true;
  }
  return false;
}

}  // namespace

int cli_main(int argc, const char* const* argv) {
  CLI::App app{"mssfem: calibrated mass-spring systems checked against deal.II finite elements"};
  app.require_subcommand(1);
  Args a;
  for (const StudyEntry& s : experiments::study_table())
    if (s.reproduce) add_study(app, s, a);
  CLI::App* reproduce = app.add_subcommand("reproduce", "Every study above");
  add_common(reproduce, a, false);
  reproduce->add_flag("--force", a.force, "Rerun studies whose results are up to date");
  for (const StudyEntry& s : experiments::study_table())
    if (!s.reproduce) add_study(app, s, a);
  add_simulate(app, a);
  app.add_subcommand("models", "List the registered models (name, description, options they read)");
  add_bench(app, a);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }

  // Under mpirun every rank runs the same command (the distributed solves are collective);
  // rank 0 writes the results, the others write into a private scratch folder removed at exit.
  const int rank = fem_reference::mpi_rank(), ranks = fem_reference::mpi_size();
  ScratchFolder scratch;
  if (rank != 0) {
    a.quiet = true;
    scratch.path = (std::filesystem::temp_directory_path() /
                    ("mssfem-rank" + std::to_string(rank) + "-" + std::to_string(::getpid())))
                       .string();
  }
  experiments::set_progress_quiet(a.quiet);
  const std::string cmd = app.get_subcommands().front()->get_name();
  // One line per failure and a status; on several ranks the job is aborted, so that no rank
  // waits for the failed one in a collective solve.
  const auto fail = [&](int status, const char* kind, const char* what) {
    const std::string who = ranks > 1 ? " (rank " + std::to_string(rank) + ")" : "";
    std::fprintf(stderr, "mssfem %s%s: %s%s\n", cmd.c_str(), who.c_str(), kind, what);
    if (ranks > 1) {
      std::fflush(stderr);
      MPI_Abort(MPI_COMM_WORLD, status);
    }
    return status;
  };
  try {
    resolve(a, cmd);
    if (ranks > 1 && !a.o.distributed)
      throw InputError("running on " + std::to_string(ranks) +
                       " MPI ranks: only the structural studies (cantilever, shear-beam, "
                       "l-shape) and run use them, with --distributed; run other commands "
                       "without mpirun");
    if (!scratch.path.empty()) a.o.out = scratch.path;
    if (print_only(a, cmd)) return 0;
    if (!a.quiet)
      std::fprintf(stderr, "mssfem %s (commit %s), BLAS: %s\n", cmd.c_str(),
                   experiments::commit_id().c_str(), experiments::blas_library().c_str());
    run_command(a, cmd);
  } catch (const InputError& e) {
    return fail(2, "input error: ", e.what());
  } catch (const SolverError& e) {
    return fail(3, "solver error: ", e.what());
  } catch (const std::exception& e) {
    return fail(1, "error: ", e.what());
  } catch (...) {  // nothing reaches the caller: every failure is one line and a status
    return fail(1, "error: ", "an exception of unknown type");
  }
  return 0;
}

}  // namespace mssfem::cli
