// The mssfem command line (cli/include/mssfem/cli/cli.hpp): every study, `run`,
// `simulate`, `models` and `bench`. `mssfem --help` documents all commands and options.
#include "mssfem/cli/cli.hpp"

#include <mpi.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "mssfem/bench/bench.hpp"
#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/drivers/transient.hpp"
#include "mssfem/experiments/drivers/verification.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/result_set.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/results/runtime_info.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::cli {
using namespace experiments;
namespace {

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

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

void add_common(CLI::App* app, CommonOptions& o, std::vector<std::string>& resolutions,
                bool& no_node_files, bool& no_large, bool& quiet) {
  app->add_option("--out", o.out, "Output directory")->capture_default_str();
  app->add_option("--model", o.models,
                  "Models, comma-separated (default: every registered model; `mssfem models` "
                  "lists them): " +
                      join(registry::model_registry().names()))
      ->delimiter(',')
      ->check(CLI::IsMember(registry::model_registry().names()));
  app->add_option("--E", o.E, "Young's modulus, Pa (> 0)");
  app->add_option("--nu", o.nu, "Poisson's ratio (-1 < nu < 0.5)");
  app->add_option("--corrective", o.corrective,
                  "Corrective-force rules, comma-separated: deformation, trace, applied, none")
      ->delimiter(',')
      ->check(CLI::IsMember({"deformation", "trace", "applied", "none"}));
  app->add_option("--mc-base", o.mc_base,
                  "The spring brick mss-mc corrects: springs-volume, or baudet (with --corrective)")
      ->check(CLI::IsMember({"springs-volume", "baudet"}))
      ->capture_default_str();
  app->add_option("--resolutions", resolutions,
                  "Resolutions NXxNYxNZ, comma-separated, coarsest first")
      ->delimiter(',');
  app->add_flag("--quick", o.quick, "Reduced parameter sets and resolutions (smoke tests)");
  app->add_flag(
      "--all", o.all,
      "Extended parameter sets beyond reproduce's 30-minute budget (poisson: nu = 0.499; "
      "large-load variants: the finite-strain reference refined up to the linear one's DOF "
      "cap)");
  app->add_flag("--no-node-files", no_node_files, "Skip per-node CSV/VTU files");
  app->add_flag("--no-large-load", no_large, "Skip the large-load (nonlinear) variant");
  app->add_option("--reference-tolerance", o.reference_tolerance,
                  "Converged-reference tolerance, fraction of max |u|")
      ->check(CLI::Range(1e-8, 0.5))
      ->capture_default_str();
  app->add_flag("--quiet", quiet, "No progress output");
}

}  // namespace

int cli_main(int argc, const char* const* argv) {
  CLI::App app{"mssfem: calibrated mass-spring systems checked against deal.II finite elements"};
  app.require_subcommand(1);
  CommonOptions o;
  std::vector<std::string> resolutions;
  bool no_node_files = false, no_large = false, quiet = false, print_parameters = false,
       force = false;
  std::string prm_file;
  struct Cmd {
    const char* name;
    const char* help;
  };
  const Cmd cmds[] = {
      {"table1", "Van Gelder 2D test (Table 1) beside the Baudet 2D element"},
      {"tensile", "Single cube and block under force-controlled stretch to 20 % (Fig. 7, 8)"},
      {"shear-element", "Single cube under imposed affine shear 0.5..10 deg (Fig. 10)"},
      {"shear-beam", "0.1x0.1x0.3 m beam, base clamped, +x traction on top (Fig. 9)"},
      {"l-shape", "Extruded L, base clamped, +x traction on top (Fig. 11)"},
      {"cantilever", "0.4x0.1x0.1 m cantilever under gravity (Fig. 12)"},
      {"poisson", "Every model for nu from 0 to 0.499 on the cantilever and the shear beam"},
      {"verification",
       "Patch tests, manufactured-solution convergence orders, MacNeal-Harder and Cook's "
       "membrane for every model"},
      {"modal",
       "Natural frequencies, mode shapes (MAC) and spurious modes of every model on the "
       "cantilever against a converged deal.II modal reference"},
      {"transient",
       "The cantilever released under sudden gravity: every model's tip history, three "
       "integrators, against a converged FEM reference exact in time (mode acceleration)"},
      {"reproduce", "Every study above"},
  };
  for (const auto& c : cmds)
    add_common(app.add_subcommand(c.name, c.help), o, resolutions, no_node_files, no_large, quiet);
  app.get_subcommand("reproduce")
      ->add_flag("--force", force, "Rerun studies whose results are up to date");
  const char* distributed_help =
      "Solve the spring models that assemble brick by brick (baudet, vangelder) on deal.II's "
      "distributed mesh over every MPI rank: mpirun -np N mssfem <study> --distributed. The "
      "reference and the other models run on each rank; rank 0 writes the results";
  CLI::App* run =
      app.add_subcommand("run", "A user's own structural study from a deal.II parameter file");
  add_common(run, o, resolutions, no_node_files, no_large, quiet);
  run->add_option("file", prm_file, "Parameter file (.prm)");
  for (CLI::App* c : {app.get_subcommand("shear-beam"), app.get_subcommand("l-shape"),
                      app.get_subcommand("cantilever"), run})
    c->add_flag("--distributed", o.distributed, distributed_help);
  run->add_flag("--print-parameters", print_parameters,
                "Print the annotated default parameters and exit");
  CLI::App* sim = app.add_subcommand(
      "simulate",
      "A triangle surface voxelized into bricks, dragged in time: .pvd series and PNG frames");
  std::string sim_out = "results/simulate";
  bool sim_no_render = false;
  sim->add_option("file", prm_file, "Parameter file (.prm)");
  sim->add_option("--out", sim_out, "Output directory (the run goes into <out>/<Name>/)")
      ->capture_default_str();
  sim->add_flag("--no-render", sim_no_render, "Skip the PNG frames and the contact sheet");
  sim->add_flag("--print-parameters", print_parameters,
                "Print the annotated default parameters and exit");
  sim->add_flag("--quiet", quiet, "No progress output");
  app.add_subcommand("models", "List the registered models (name, description, options they read)");
  CLI::App* bench = app.add_subcommand("bench", "Performance benchmarks: bench.csv, bench.md");
  bench::BenchOptions bo;
  bench->add_option("--out", bo.out, "Output directory")->capture_default_str();
  bench->add_flag("--quick", bo.quick, "Small meshes (smoke test)");
  bench
      ->add_option(
          "--only", bo.only,
          "Sections: explicit, static, dynamics, scaling, mss-mc, voxelize, realtime "
          "(all by default), distributed (1 and 2 MPI ranks; only when named; about 15 minutes "
          "on 2 cores, 13 of them at 1e6 bricks, see --max-bricks)")
      ->delimiter(',')
      ->check(CLI::IsMember({"explicit", "static", "dynamics", "scaling", "mss-mc", "voxelize",
                             "realtime", "distributed"}));
  bench
      ->add_option("--max-bricks", bo.max_scaling_bricks,
                   "Largest cube of the scaling and distributed sections, bricks")
      ->capture_default_str();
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
    quiet = true;
    scratch.path = (std::filesystem::temp_directory_path() /
                    ("mssfem-rank" + std::to_string(rank) + "-" + std::to_string(::getpid())))
                       .string();
  }
  set_progress_quiet(quiet);
  o.node_files = !no_node_files;
  o.large_load = !no_large;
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
    for (const auto& r : resolutions) o.resolutions.push_back(mesh::parse_resolution(r));
    if (o.nu && !(*o.nu > -1.0 && *o.nu < 0.5))
      throw InputError("--nu " + format_number(*o.nu) + ": must satisfy -1 < nu < 0.5");
    if (o.E && !(*o.E > 0.0 && std::isfinite(*o.E)))
      throw InputError("--E " + format_number(*o.E) + ": must be finite and > 0 Pa");
    // Only the element studies compare several corrective rules; the others run one.
    if (o.corrective.size() > 1 && cmd != "table1" && cmd != "tensile" && cmd != "shear-element") {
      std::string list;
      for (const auto& r : o.corrective) list += (list.empty() ? "" : ",") + r;
      throw InputError("--corrective " + list + ": `mssfem " + cmd +
                       "` runs one corrective rule (only table1, tensile and shear-element "
                       "compare several)");
    }
    // `--out --quiet` hands the next option to --out as its value.
    for (const std::string* dir : {&o.out, &sim_out, &bo.out})
      if (dir->empty() || dir->front() == '-')
        throw InputError("--out '" + *dir + "': " +
                         (dir->empty() ? std::string("must name a folder")
                                       : "looks like an option, not a folder (write ./" + *dir +
                                             " for a folder of that name)"));
    if (ranks > 1 && !o.distributed)
      throw InputError("running on " + std::to_string(ranks) +
                       " MPI ranks: only the structural "
                       "studies (cantilever, shear-beam, l-shape) and run use them, with "
                       "--distributed; run other commands without mpirun");
    if (!scratch.path.empty()) o.out = scratch.path;
    if (cmd == "models") {
      std::fputs(registry::models_table().c_str(), stdout);
      return 0;
    }
    if (cmd == "run" && print_parameters) {
      print_default_parameters();
      return 0;
    }
    if (cmd == "simulate" && print_parameters) {
      print_simulate_parameters();
      return 0;
    }
    if (!quiet)
      std::fprintf(stderr, "mssfem %s (commit %s), BLAS: %s\n", cmd.c_str(), commit_id().c_str(),
                   blas_library().c_str());
    // One command per output folder at a time; each study's files are published together.
    const std::string& out = cmd == "simulate" ? sim_out : cmd == "bench" ? bo.out : o.out;
    const OutputLock lock(out);
    const auto in_set = [&](const std::string& name, const StudyRun& run) {
      write_result_set(o.out, name, [&](const std::string& staging) {
        CommonOptions staged = o;
        staged.out = staging;
        run(staged);
      });
    };
    const auto& table = studies();
    const auto study = std::find_if(table.begin(), table.end(),
                                    [&](const auto& entry) { return entry.first == cmd; });
    if (study != table.end())
      in_set(cmd, study->second);
    else if (cmd == "bench")
      bench::run_bench(bo);  // two files, each written atomically, under the lock
    else if (cmd == "reproduce")
      run_reproduce(o, force);  // a result set per study
    else if (cmd == "run") {
      if (prm_file.empty())
        throw InputError("run: a parameter file is required (see --print-parameters)");
      in_set("run", [&](const CommonOptions& s) { run_parameter_file(prm_file, s); });
    } else if (cmd == "simulate") {
      if (prm_file.empty())
        throw InputError("simulate: a parameter file is required (see --print-parameters)");
      SimulateSpec spec = read_simulate_parameters(prm_file);
      if (sim_no_render) spec.render = false;
      write_result_set(sim_out, "simulate",
                       [&](const std::string& staging) { run_simulation(spec, staging); });
    }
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
