// Structural studies (Fig. 9, 11, 12): per-node displacement error of each model against one
// converged deal.II reference, at every resolution (model.md section 7).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "mssfem/distributed/mss_distributed.hpp"
#include "mssfem/experiments/drivers/study_table.hpp"
#include "mssfem/experiments/results/error_metrics.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

constexpr int kLargeLoadMaxNodes = 10000;  // the large-load variant's size limit
constexpr int kLargeLoadSteps = 10;        // load steps of the large-load variant

// Union of the node positions of every resolution; index[r][n] is node n of resolution r.
struct SamplePoints {
  Eigen::MatrixX3d points;
  std::vector<std::vector<int>> index;
};

SamplePoints union_of_nodes(const std::vector<mesh::Problem>& problems, double scale) {
  SamplePoints s;
  std::map<std::array<long long, 3>, int> seen;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : problems) {
    std::vector<int> idx(static_cast<size_t>(p.mesh.num_nodes()));
    for (int n = 0; n < p.mesh.num_nodes(); ++n) {
      std::array<long long, 3> key;
      for (int d = 0; d < 3; ++d)
        key[static_cast<size_t>(d)] = std::llround(p.mesh.nodes(n, d) / scale * 1e9);
      auto [it, inserted] = seen.emplace(key, static_cast<int>(pts.size()));
      if (inserted) pts.push_back(p.mesh.nodes.row(n).transpose());
      idx[static_cast<size_t>(n)] = it->second;
    }
    s.index.push_back(std::move(idx));
  }
  s.points.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) s.points.row(static_cast<Eigen::Index>(i)) = pts[i];
  return s;
}

mesh::Field scaled(mesh::Field f, double s) {
  if (!f) return f;
  return [f = std::move(f), s](const Eigen::Vector3d& x) -> Eigen::Vector3d { return s * f(x); };
}

mesh::Problem scaled_loads(mesh::Problem p, double s) {
  for (auto& t : p.tractions) {
    t.traction *= s;
    t.field = scaled(t.field, s);
  }
  for (auto& l : p.point_loads) l.force *= s;
  if (p.gravity) *p.gravity *= s;
  p.body_force = scaled(p.body_force, s);
  for (auto& d : p.dirichlet) {
    d.value *= s;
    d.field = scaled(d.field, s);
  }
  return p;
}

// Three significant digits, for progress lines.
std::string short_number(const double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3g", v);
  return b;
}

nlohmann::json table_json(const std::vector<fem_reference::ConvergenceRow>& rows,
                          const bool finite_strain = false) {
  nlohmann::json table = nlohmann::json::array();
  for (const auto& row : rows) {
    nlohmann::json r = {{"degree", row.degree},       {"refinements", row.refinements},
                        {"dofs", row.dofs},           {"change", row.change},
                        {"max_abs_u", row.max_abs_u}, {"iterations", row.iterations},
                        {"seconds", row.seconds},     {"solver", row.solver}};
    if (finite_strain) {
      r["newton_iterations"] = row.newton_iterations;
      r["from_previous_level"] = row.nested;
    }
    table.push_back(r);
  }
  return table;
}

struct ModelRun {
  Eigen::MatrixX3d u;
  double seconds = 0;
  nlohmann::json info;
};

ModelRun run_model(const std::string& model, const mesh::Problem& p, const StructuralSpec& spec,
                   int load_steps, bool distributed, const std::string& pvtu_directory = {},
                   const std::string& pvtu_name = {}) {
  const auto t0 = std::chrono::steady_clock::now();
  const models::ModelSettings& settings = spec.settings;
  const models::ModelEntry& entry = registry::model_registry().at(model);
  models::StaticRun s;
  if (distributed && entry.brick_model) {
    // Collective over every rank: the per-brick model on deal.II's distributed mesh.
    models::require_accepts(entry, p.mesh);
    distributed::DistributedOptions d;
    d.load_steps = load_steps;
    d.pvtu_directory = pvtu_directory;
    d.pvtu_name = pvtu_name;
    const auto r = distributed::solve_static(
        p, [&](const mesh::HexMesh& bricks) { return entry.brick_model(p, bricks, settings); }, d);
    s.u = r.u;
    s.info = {{"linear_solver", r.solver},
              {"newton_iterations", r.newton_iterations},
              {"load_steps", load_steps},
              {"mpi_ranks", r.ranks},
              {"gmres_iterations", r.gmres_per_step},
              {"near_null_space", r.near_null_space},
              {"peak_rss_mib_largest_rank", r.peak_rss_mib}};
    if (!r.pvtu_files.empty()) s.info["pvtu"] = r.pvtu_files.front();
  } else {
    s = registry::model_registry().solve(model, p, settings, load_steps);
  }
  ModelRun r;
  r.u = std::move(s.u);
  r.info = std::move(s.info);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

std::vector<bool> dirichlet_nodes(const mesh::Problem& p) {
  std::vector<bool> ex(static_cast<size_t>(p.mesh.num_nodes()), false);
  for (const auto& [dof, v] : mesh::dirichlet_dofs(p)) ex[static_cast<size_t>(dof / 3)] = true;
  return ex;
}

void write_node_files(const std::string& stem, const mesh::Problem& p, const Eigen::MatrixX3d& u,
                      const Eigen::MatrixX3d& u_ref, const NodeErrors& e) {
  CsvTable t({"x", "y", "z", "ux", "uy", "uz", "ux_ref", "uy_ref", "uz_ref", "err_rel", "err_nrm"});
  for (int n = 0; n < p.mesh.num_nodes(); ++n)
    t.add({p.mesh.nodes(n, 0), p.mesh.nodes(n, 1), p.mesh.nodes(n, 2), u(n, 0), u(n, 1), u(n, 2),
           u_ref(n, 0), u_ref(n, 1), u_ref(n, 2), e.err_rel[n], e.err_nrm[n]});
  t.write(stem + ".csv");
  mesh::write_vtu(stem + ".vtu", p.mesh,
                  {{"displacement", u},
                   {"reference_displacement", u_ref},
                   {"error_rel", e.err_rel},
                   {"error_nrm", e.err_nrm}});
}

// ---- The study's state and its phases ------------------------------------------------------

const std::vector<std::string> kColumns = {"model",   "resolution", "nodes",    "mean_rel",
                                           "sd_rel",  "max_rel",    "mean_nrm", "sd_nrm",
                                           "max_nrm", "solve_s"};

struct StructuralStudy {
  StructuralStudy(const StructuralSpec& s, const CommonOptions& options) : spec(s), o(options) {}
  const StructuralSpec& spec;
  const CommonOptions& o;
  std::vector<mesh::Problem> problems;  ///< one per resolution, validated
  std::vector<std::string> models, skipped_models;
  SamplePoints samples;
  std::unique_ptr<Progress> progress;
  // The converged linear reference, on the coarsest mesh (or the spec's reference mesh).
  fem_reference::ConvergenceOptions co;
  std::string ref_mesh;
  mesh::Problem ref_problem;
  fem_reference::ConvergedReference ref;
  double ref_seconds = 0, ref_max = 0;
  // The large-load variant: every load times large_scale, against a finite-strain reference.
  double large_scale = 1;
  fem_reference::ConvergenceOptions large_co;
  fem_reference::FiniteStrainOptions large_fs;
  fem_reference::ConvergedFiniteStrain large_ref;
  double large_ref_seconds = 0;
  CsvTable summary{kColumns}, large{kColumns};
  nlohmann::json runs = nlohmann::json::array();
  nlohmann::json phase_seconds = nlohmann::json::object();
};

// Every problem built and validated, the models chosen, before any work.
void inputs(StructuralStudy& st) {
  const StructuralSpec& spec = st.spec;
  std::filesystem::create_directories(st.o.out);
  for (const auto& r : spec.resolutions) {
    st.problems.push_back(spec.build(r));
    mesh::validate(st.problems.back());
  }
  if (st.problems.empty()) throw InputError(spec.name + ": no resolution given");
  const auto& registry = registry::model_registry();
  st.models = !st.o.models.empty()   ? st.o.models
              : !spec.models.empty() ? spec.models
                                     : registry.names();
  registry::check_models(st.models, "--model");
  // By default every registered model that takes the meshes (box-brick models skip general
  // ones); a model named explicitly that refuses them is an error (Registry::solve).
  if (st.o.models.empty() && spec.models.empty()) {
    std::vector<std::string> kept;
    for (const auto& m : st.models) {
      bool ok = true;
      for (const auto& p : st.problems) ok = ok && models::accepts(registry.at(m), p.mesh);
      (ok ? kept : st.skipped_models).push_back(m);
    }
    st.models = kept;
  }
}

// Every model on every resolution, before the reference: a model that cannot take a problem
// (Baudet's eq. (10) limit on nu and the brick's aspect ratio, a mesh it refuses) is refused now.
void validate(StructuralStudy& st) {
  for (const auto& m : st.models)
    for (size_t i = 0; i < st.problems.size(); ++i) {
      try {
        registry::model_registry().validate(m, st.problems[i], st.spec.settings);
      } catch (const InputError& e) {
        throw InputError(st.spec.name + " " + st.spec.resolutions[i] + ", model " + m + ": " +
                         e.what());
      }
    }
  st.samples = union_of_nodes(st.problems, st.spec.characteristic_length);
  st.progress = std::make_unique<Progress>(
      st.spec.name,
      (st.o.large_load ? 2 : 1) * (1 + static_cast<int>(st.problems.size() * st.models.size())));
}

// A progress line before each refinement level (a level can take minutes).
std::function<void(const fem_reference::RefinementStep&, long long)> announce(
    Progress& progress, const std::string& what) {
  return [&progress, what](const fem_reference::RefinementStep& st, long long dofs) {
    progress.note(what + " Q" + std::to_string(st.degree) + " r" + std::to_string(st.refinements) +
                  ": solving about " + std::to_string(dofs) + " DOFs");
  };
}

// One converged reference on the coarsest mesh (every resolution is the same continuum problem:
// tractions and gravity are integrated exactly, Dirichlet sets are the same planes).
void linear_reference(StructuralStudy& st) {
  const StructuralSpec& spec = st.spec;
  Progress& progress = *st.progress;
  st.co.tolerance = st.o.reference_tolerance;
  st.co.max_dofs = st.o.reference_max_dofs;
  // Beyond the default (p, r) sequence: the L-shape's re-entrant edge converges slowly at its
  // nodes (2.1e-3 change at Q2 r3, 82k DOFs, from its 2x2x2 coarse mesh).
  st.co.steps.push_back({3, 3});
  st.co.steps.push_back({2, 4});
  st.co.on_level = [&progress](const fem_reference::ConvergenceRow& row) {
    progress.note("reference Q" + std::to_string(row.degree) + " r" +
                  std::to_string(row.refinements) + ": " + std::to_string(row.dofs) + " DOFs, " +
                  short_number(row.seconds) + " s, change " + short_number(row.change));
  };
  st.co.on_start = announce(progress, "reference");
  const auto t_ref = std::chrono::steady_clock::now();
  st.ref_mesh =
      spec.reference_resolution.empty() ? spec.resolutions.front() : spec.reference_resolution;
  st.ref_problem =
      spec.reference_resolution.empty() ? st.problems.front() : spec.build(st.ref_mesh);
  st.ref = fem_reference::converged_reference(st.ref_problem, st.samples.points, st.co);
  st.ref_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ref).count();
  progress.step("reference " + std::to_string(st.ref.solution.dofs) + " DOFs, change " +
                format_number(st.ref.final_change));
  const Eigen::MatrixX3d& u = st.ref.solution.u_at_points;
  for (Eigen::Index i = 0; i < u.rows(); ++i) st.ref_max = std::max(st.ref_max, u.row(i).norm());
  // The large-load variant: every load times the spec's factor (or the factor that makes the
  // linear reference's max |u| 20 % of the characteristic length).
  st.large_scale = spec.large_load_factor > 0 ? spec.large_load_factor
                   : st.ref_max > 0           ? 0.2 * spec.characteristic_length / st.ref_max
                                              : 1.0;
}

// Against a finite-strain (SVK) reference converged on the same coarse mesh; refinement stops at
// kFiniteStrainMaxDofs.
void large_load_reference(StructuralStudy& st) {
  st.large_co = st.co;
  st.large_fs.law = materials::HyperelasticLaw::svk;
  if (!st.o.large_load) return;
  Progress& progress = *st.progress;
  // --quick (smoke tests): the first steps only, not converged (recorded as such).
  const long long cap = st.co.max_dofs;
  st.large_co.max_dofs =
      st.o.quick ? std::min(cap, 4000LL) : (st.o.all ? cap : std::min(cap, kFiniteStrainMaxDofs));
  st.large_co.require_converged = false;  // recorded in the JSON and the progress line
  // Newton solves one SPD system per iteration: CHOLMOD's factorization beats an AMG set-up
  // plus CG up to ~1e5 DOFs here (8k Q2: 0.1 s against 0.25 s per iteration).
  st.large_co.fem.direct_max_dofs = 100000;
  st.large_co.on_start = announce(progress, "finite-strain reference");
  st.large_co.on_level = [&progress](const fem_reference::ConvergenceRow& row) {
    progress.note("finite-strain reference Q" + std::to_string(row.degree) + " r" +
                  std::to_string(row.refinements) + ": " + std::to_string(row.dofs) + " DOFs, " +
                  std::to_string(row.newton_iterations) + " Newton iterations" +
                  (row.nested ? " from the previous level, " : " in load increments, ") +
                  short_number(row.seconds) + " s, change " + short_number(row.change));
  };
  const auto t0 = std::chrono::steady_clock::now();
  st.large_ref = fem_reference::converged_finite_strain(
      scaled_loads(st.ref_problem, st.large_scale), st.samples.points, st.large_co, st.large_fs);
  st.large_ref_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  progress.step("finite-strain reference " + std::to_string(st.large_ref.solution.fem.dofs) +
                " DOFs, change " + format_number(st.large_ref.final_change) +
                (st.large_ref.converged ? "" : " (not converged)"));
}

/// The references at the nodes of resolution r.
Eigen::MatrixX3d at_nodes(const StructuralStudy& st, const Eigen::MatrixX3d& u_all, size_t r) {
  const mesh::Problem& p = st.problems[r];
  Eigen::MatrixX3d u(p.mesh.num_nodes(), 3);
  for (int n = 0; n < p.mesh.num_nodes(); ++n)
    u.row(n) = u_all.row(st.samples.index[r][static_cast<size_t>(n)]);
  return u;
}

/// One model at one resolution and load variant: a row of its table, its per-node files and
/// its record. A large-load solve that does not converge is retried once with twice the load
/// steps, then reported, not fatal to the study.
void run_variant(StructuralStudy& st, size_t r, const std::string& m, bool is_large,
                 const Eigen::MatrixX3d& ref_u, const std::vector<bool>& excluded) {
  const mesh::Problem& p = st.problems[r];
  const std::string& rn = st.spec.resolutions[r];
  Progress& progress = *st.progress;
  if (is_large && !registry::model_registry().at(m).geometrically_nonlinear) {
    progress.step(m + " " + rn + " large (skipped: small-strain model)");
    return;
  }
  if (is_large && p.mesh.num_nodes() > kLargeLoadMaxNodes) {
    // Each nonlinear load step refactors the unsymmetric tangent (UMFPACK): minutes here.
    st.runs.push_back({{"model", m},
                       {"resolution", rn},
                       {"variant", "large-load"},
                       {"skipped", "more than " + std::to_string(kLargeLoadMaxNodes) + " nodes"}});
    progress.step(m + " " + rn + " large (skipped: > " + std::to_string(kLargeLoadMaxNodes) +
                  " nodes)");
    return;
  }
  const std::string stem = st.spec.name + (is_large ? "_large_" : "_") + m + "_" + rn;
  const mesh::Problem& pv = is_large ? scaled_loads(p, st.large_scale) : p;
  ModelRun run;
  std::string failure;
  for (int steps = is_large ? kLargeLoadSteps : 1;; steps *= 2) {
    try {
      // Distributed: each rank also writes its part of the displacement (.pvtu).
      run = run_model(m, pv, st.spec, steps, st.o.distributed, st.o.out,
                      st.o.node_files ? stem : std::string());
      failure.clear();
      break;
    } catch (const SolverError& e) {
      if (!is_large) throw;
      failure = std::string(e.what()) + " (" + std::to_string(steps) + " load steps)";
      if (steps >= 2 * kLargeLoadSteps) break;
    }
  }
  if (!failure.empty()) {
    st.runs.push_back(
        {{"model", m}, {"resolution", rn}, {"variant", "large-load"}, {"failed", failure}});
    progress.step(m + " " + rn + " large: FAILED (" + failure + ")");
    return;
  }
  const NodeErrors e = node_errors(run.u, ref_u, excluded);
  (is_large ? st.large : st.summary)
      .add({m, rn, static_cast<long long>(p.mesh.num_nodes()), e.rel.mean, e.rel.sd, e.rel.max,
            e.nrm.mean, e.nrm.sd, e.nrm.max, run.seconds});
  if (st.o.node_files) write_node_files(st.o.out + "/" + stem, p, run.u, ref_u, e);
  if (st.spec.per_run && !is_large) st.spec.per_run(m, rn, p, run.u, ref_u);
  nlohmann::json info = run.info;
  info["model"] = m;
  info["resolution"] = rn;
  info["variant"] = is_large ? "large-load" : "small-load";
  info["nodes"] = p.mesh.num_nodes();
  info["bricks"] = p.mesh.num_bricks();
  st.runs.push_back(info);
  progress.step(m + " " + rn + (is_large ? " large" : "") + ": mean_rel " +
                format_number(e.rel.mean));
}

// Every model at every resolution, small load then large.
void model_runs(StructuralStudy& st) {
  for (size_t r = 0; r < st.problems.size(); ++r) {
    const mesh::Problem& p = st.problems[r];
    const Eigen::MatrixX3d u_ref = at_nodes(st, st.ref.solution.u_at_points, r);
    const std::vector<bool> excluded = dirichlet_nodes(p);
    Eigen::MatrixX3d u_large(p.mesh.num_nodes(), 3);
    if (st.o.large_load) {
      u_large = at_nodes(st, st.large_ref.solution.fem.u_at_points, r);
      // How wrong linear theory is at this load: the linear reference, scaled.
      const NodeErrors e = node_errors(u_ref * st.large_scale, u_large, excluded);
      st.large.add({std::string("linear-reference"), st.spec.resolutions[r],
                    static_cast<long long>(p.mesh.num_nodes()), e.rel.mean, e.rel.sd, e.rel.max,
                    e.nrm.mean, e.nrm.sd, e.nrm.max, 0.0});
    }
    for (const auto& m : st.models)
      for (int variant = 0; variant < (st.o.large_load ? 2 : 1); ++variant)
        run_variant(st, r, m, variant == 1, variant == 1 ? u_large : u_ref, excluded);
  }
}

nlohmann::json large_reference_json(const StructuralStudy& st) {
  const auto& fs = st.large_ref.solution;
  return {{"law", fs.law},
          {"load_factor", st.large_scale},
          {"converged", st.large_ref.converged},
          {"final_change", st.large_ref.final_change},
          {"tolerance", st.large_co.tolerance},
          {"max_dofs", st.large_co.max_dofs},
          {"dofs", fs.fem.dofs},
          {"degree", fs.fem.degree},
          {"refinements", fs.fem.refinements},
          {"max_abs_u", fs.fem.max_abs_u},
          {"newton_iterations", fs.newton_iterations},
          {"load_increments", fs.steps.size()},
          {"failed_increments", fs.failures},
          {"min_det_F", fs.min_J},
          {"initial_load_steps", st.large_fs.load_steps},
          {"newton_rtol", st.large_fs.newton_rtol},
          {"seconds", st.large_ref_seconds},
          {"coarse_mesh", st.ref_mesh},
          {"convergence_table", table_json(st.large_ref.table, true)}};
}

void write(StructuralStudy& st) {
  const StructuralSpec& spec = st.spec;
  st.summary.write(st.o.out + "/" + spec.name + ".csv");
  if (st.o.large_load) st.large.write(st.o.out + "/" + spec.name + "_large.csv");
  nlohmann::json j = run_record(spec.name);
  j["options"] = options_json(st.o);
  nlohmann::json inputs;
  if (spec.describe) spec.describe(inputs);
  inputs["resolutions"] = spec.resolutions;
  inputs["models"] = st.models;
  if (!st.skipped_models.empty()) inputs["skipped_models (box bricks only)"] = st.skipped_models;
  inputs.update(spec.settings.json(registry::model_registry().options()));
  inputs["E"] = spec.E;
  inputs["nu"] = spec.nu;
  inputs["large_load_scale"] = st.large_scale;
  j["inputs"] = inputs;
  if (st.o.large_load) j["large_load_reference"] = large_reference_json(st);
  j["reference"] = {
      {"converged", st.ref.converged},    {"final_change", st.ref.final_change},
      {"tolerance", st.co.tolerance},     {"dofs", st.ref.solution.dofs},
      {"degree", st.ref.solution.degree}, {"refinements", st.ref.solution.refinements},
      {"max_abs_u", st.ref_max},          {"seconds", st.ref_seconds},
      {"coarse_mesh", st.ref_mesh},       {"convergence_table", table_json(st.ref.table)}};
  j["runs"] = st.runs;
  j["phase_seconds"] = st.phase_seconds;
  if (spec.finish) spec.finish(st.o.out, j);
  write_json(st.o.out + "/" + spec.name + ".json", j);
}

}  // namespace

CsvTable run_structural(const StructuralSpec& spec, const CommonOptions& o) {
  StructuralStudy st(spec, o);
  run_phases(st, {{"inputs", inputs},
                  {"validate", validate},
                  {"reference", linear_reference},
                  {"large-load reference", large_load_reference},
                  {"model runs", model_runs},
                  {"write", write}});
  return st.summary;
}

}  // namespace mssfem::experiments
