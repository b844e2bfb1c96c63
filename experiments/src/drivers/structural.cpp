// Structural studies (Fig. 9, 11, 12): per-node displacement error of each model against one
// converged deal.II reference, at every resolution (model.md section 7).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>

#include "mssfem/distributed/mss_distributed.hpp"
#include "mssfem/experiments/results/error_metrics.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/forces/corrective.hpp"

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
  models::ModelSettings settings;
  settings.rule = mss::parse_corrective_rule(spec.corrective);
  settings.mc_base = models::parse_mc_base(spec.mc_base);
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

}  // namespace

CsvTable run_structural(const StructuralSpec& spec, const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  // Build and validate every problem before any work.
  std::vector<mesh::Problem> problems;
  for (const auto& r : spec.resolutions) {
    problems.push_back(spec.build(r));
    mesh::validate(problems.back());
  }
  if (problems.empty()) throw InputError(spec.name + ": no resolution given");
  std::vector<std::string> models = !o.models.empty()      ? o.models
                                    : !spec.models.empty() ? spec.models
                                                           : registry::model_registry().names();
  registry::check_models(models, "--model");
  // By default every registered model that takes the meshes (box-brick models skip general
  // ones); a model named explicitly that refuses them is an error (Registry::solve).
  std::vector<std::string> skipped_models;
  if (o.models.empty() && spec.models.empty()) {
    std::vector<std::string> kept;
    for (const auto& m : models) {
      bool ok = true;
      for (const auto& p : problems) ok = ok && models::accepts(registry::model_registry().at(m), p.mesh);
      (ok ? kept : skipped_models).push_back(m);
    }
    models = kept;
  }
  // Every model on every resolution, before the reference: a model that cannot take a problem
  // (Baudet's eq. (10) limit on nu and the brick's aspect ratio, a mesh it refuses) is refused now.
  {
    models::ModelSettings settings;
    settings.rule = mss::parse_corrective_rule(spec.corrective);
    settings.mc_base = models::parse_mc_base(spec.mc_base);
    for (const auto& m : models)
      for (size_t i = 0; i < problems.size(); ++i) {
        try {
          registry::model_registry().validate(m, problems[i], settings);
        } catch (const InputError& e) {
          throw InputError(spec.name + " " + spec.resolutions[i] + ", model " + m + ": " +
                           e.what());
        }
      }
  }
  const SamplePoints samples = union_of_nodes(problems, spec.characteristic_length);

  Progress progress(
      spec.name, (o.large_load ? 2 : 1) * (1 + static_cast<int>(problems.size() * models.size())));
  // One converged reference on the coarsest mesh (every resolution is the same continuum
  // problem: tractions and gravity are integrated exactly, Dirichlet sets are the same planes).
  fem_reference::ConvergenceOptions co;
  co.tolerance = o.reference_tolerance;
  co.max_dofs = o.reference_max_dofs;
  // Beyond the default (p, r) sequence: the L-shape's re-entrant edge converges slowly at its
  // nodes (2.1e-3 change at Q2 r3, 82k DOFs, from its 2x2x2 coarse mesh).
  co.steps.push_back({3, 3});
  co.steps.push_back({2, 4});
  co.on_level = [&](const fem_reference::ConvergenceRow& row) {
    progress.note("reference Q" + std::to_string(row.degree) + " r" +
                  std::to_string(row.refinements) + ": " + std::to_string(row.dofs) + " DOFs, " +
                  short_number(row.seconds) + " s, change " + short_number(row.change));
  };
  // A progress line before each refinement level (a level can take minutes).
  const auto announce = [&](const std::string& what) {
    return [&progress, what](const fem_reference::RefinementStep& st, long long dofs) {
      progress.note(what + " Q" + std::to_string(st.degree) + " r" +
                    std::to_string(st.refinements) + ": solving about " + std::to_string(dofs) +
                    " DOFs");
    };
  };
  co.on_start = announce("reference");
  const auto t_ref = std::chrono::steady_clock::now();
  const std::string& ref_mesh =
      spec.reference_resolution.empty() ? spec.resolutions.front() : spec.reference_resolution;
  const mesh::Problem ref_problem =
      spec.reference_resolution.empty() ? problems.front() : spec.build(ref_mesh);
  const fem_reference::ConvergedReference ref =
      fem_reference::converged_reference(ref_problem, samples.points, co);
  const double ref_seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t_ref).count();
  progress.step("reference " + std::to_string(ref.solution.dofs) + " DOFs, change " +
                format_number(ref.final_change));
  const Eigen::MatrixX3d& u_ref_all = ref.solution.u_at_points;
  double ref_max = 0;
  for (Eigen::Index i = 0; i < u_ref_all.rows(); ++i)
    ref_max = std::max(ref_max, u_ref_all.row(i).norm());

  const std::vector<std::string> columns = {"model",   "resolution", "nodes",    "mean_rel",
                                            "sd_rel",  "max_rel",    "mean_nrm", "sd_nrm",
                                            "max_nrm", "solve_s"};
  CsvTable summary(columns), large(columns);
  nlohmann::json runs = nlohmann::json::array();
  // Large-load variant: every load times the spec's factor (or the factor that makes the linear
  // reference's max |u| 20 % of the characteristic length), against a finite-strain (SVK)
  // reference converged on the same coarse mesh; refinement stops at kFiniteStrainMaxDofs.
  const double large_scale = spec.large_load_factor > 0 ? spec.large_load_factor
                             : ref_max > 0              ? 0.2 * spec.characteristic_length / ref_max
                                                        : 1.0;
  fem_reference::ConvergedFiniteStrain large_ref;
  fem_reference::ConvergenceOptions large_co = co;
  fem_reference::FiniteStrainOptions large_fs;
  large_fs.law = materials::HyperelasticLaw::svk;
  double large_ref_seconds = 0;
  if (o.large_load) {
    // --quick (smoke tests): the first steps only, not converged (recorded as such).
    large_co.max_dofs = o.quick
                            ? std::min(co.max_dofs, 4000LL)
                            : (o.all ? co.max_dofs : std::min(co.max_dofs, kFiniteStrainMaxDofs));
    large_co.require_converged = false;  // recorded in the JSON and the progress line
    // Newton solves one SPD system per iteration: CHOLMOD's factorization beats an AMG set-up
    // plus CG up to ~1e5 DOFs here (8k Q2: 0.1 s against 0.25 s per iteration).
    large_co.fem.direct_max_dofs = 100000;
    large_co.on_start = announce("finite-strain reference");
    large_co.on_level = [&](const fem_reference::ConvergenceRow& row) {  // with Newton's count
      progress.note("finite-strain reference Q" + std::to_string(row.degree) + " r" +
                    std::to_string(row.refinements) + ": " + std::to_string(row.dofs) + " DOFs, " +
                    std::to_string(row.newton_iterations) + " Newton iterations" +
                    (row.nested ? " from the previous level, " : " in load increments, ") +
                    short_number(row.seconds) + " s, change " + short_number(row.change));
    };
    const auto t0 = std::chrono::steady_clock::now();
    large_ref = fem_reference::converged_finite_strain(scaled_loads(ref_problem, large_scale),
                                                       samples.points, large_co, large_fs);
    large_ref_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    progress.step("finite-strain reference " + std::to_string(large_ref.solution.fem.dofs) +
                  " DOFs, change " + format_number(large_ref.final_change) +
                  (large_ref.converged ? "" : " (not converged)"));
  }
  const Eigen::MatrixX3d& u_large_all = large_ref.solution.fem.u_at_points;
  for (size_t r = 0; r < problems.size(); ++r) {
    const mesh::Problem& p = problems[r];
    Eigen::MatrixX3d u_ref(p.mesh.num_nodes(), 3);
    for (int n = 0; n < p.mesh.num_nodes(); ++n)
      u_ref.row(n) = u_ref_all.row(samples.index[r][static_cast<size_t>(n)]);
    const std::vector<bool> excluded = dirichlet_nodes(p);
    const std::string& rn = spec.resolutions[r];
    const auto stem = [&](const std::string& m, bool is_large) {  // of the per-node files
      return spec.name + (is_large ? "_large_" : "_") + m + "_" + rn;
    };
    Eigen::MatrixX3d u_large(p.mesh.num_nodes(), 3);
    if (o.large_load) {
      for (int n = 0; n < p.mesh.num_nodes(); ++n)
        u_large.row(n) = u_large_all.row(samples.index[r][static_cast<size_t>(n)]);
      // How wrong linear theory is at this load: the linear reference, scaled.
      const NodeErrors e = node_errors(u_ref * large_scale, u_large, excluded);
      large.add({std::string("linear-reference"), rn, static_cast<long long>(p.mesh.num_nodes()),
                 e.rel.mean, e.rel.sd, e.rel.max, e.nrm.mean, e.nrm.sd, e.nrm.max, 0.0});
    }
    for (const auto& m : models) {
      for (int variant = 0; variant < (o.large_load ? 2 : 1); ++variant) {
        const bool is_large = variant == 1;
        if (is_large && !registry::model_registry().at(m).geometrically_nonlinear) {
          progress.step(m + " " + rn + " large (skipped: small-strain model)");
          continue;
        }
        if (is_large && p.mesh.num_nodes() > kLargeLoadMaxNodes) {
          // Each nonlinear load step refactors the unsymmetric tangent (UMFPACK): minutes here.
          runs.push_back(
              {{"model", m},
               {"resolution", rn},
               {"variant", "large-load"},
               {"skipped", "more than " + std::to_string(kLargeLoadMaxNodes) + " nodes"}});
          progress.step(m + " " + rn + " large (skipped: > " + std::to_string(kLargeLoadMaxNodes) +
                        " nodes)");
          continue;
        }
        const mesh::Problem& pv = is_large ? scaled_loads(p, large_scale) : p;
        ModelRun run;
        std::string failure;
        // A large-load solve that does not converge is retried once with twice the load steps,
        // then reported, not fatal to the study.
        for (int steps = is_large ? kLargeLoadSteps : 1;; steps *= 2) {
          try {
            // Distributed: each rank also writes its part of the displacement (.pvtu).
            run = run_model(m, pv, spec, steps, o.distributed, o.out,
                            o.node_files ? stem(m, is_large) : std::string());
            failure.clear();
            break;
          } catch (const SolverError& e) {
            if (!is_large) throw;
            failure = std::string(e.what()) + " (" + std::to_string(steps) + " load steps)";
            if (steps >= 2 * kLargeLoadSteps) break;
          }
        }
        if (!failure.empty()) {
          runs.push_back(
              {{"model", m}, {"resolution", rn}, {"variant", "large-load"}, {"failed", failure}});
          progress.step(m + " " + rn + " large: FAILED (" + failure + ")");
          continue;
        }
        const Eigen::MatrixX3d& ref_u = is_large ? u_large : u_ref;
        const NodeErrors e = node_errors(run.u, ref_u, excluded);
        CsvTable& table = is_large ? large : summary;
        table.add({m, rn, static_cast<long long>(p.mesh.num_nodes()), e.rel.mean, e.rel.sd,
                   e.rel.max, e.nrm.mean, e.nrm.sd, e.nrm.max, run.seconds});
        if (o.node_files) write_node_files(o.out + "/" + stem(m, is_large), p, run.u, ref_u, e);
        if (spec.per_run && !is_large) spec.per_run(m, rn, p, run.u, ref_u);
        nlohmann::json info = run.info;
        info["model"] = m;
        info["resolution"] = rn;
        info["variant"] = is_large ? "large-load" : "small-load";
        info["nodes"] = p.mesh.num_nodes();
        info["bricks"] = p.mesh.num_bricks();
        runs.push_back(info);
        progress.step(m + " " + rn + (is_large ? " large" : "") + ": mean_rel " +
                      format_number(e.rel.mean));
      }
    }
  }
  summary.write(o.out + "/" + spec.name + ".csv");
  if (o.large_load) large.write(o.out + "/" + spec.name + "_large.csv");

  nlohmann::json j = run_record(spec.name);
  j["options"] = options_json(o);
  nlohmann::json inputs;
  if (spec.describe) spec.describe(inputs);
  const std::vector<std::string>& res = spec.resolutions;
  inputs["resolutions"] = res;
  inputs["models"] = models;
  if (!skipped_models.empty()) inputs["skipped_models (box bricks only)"] = skipped_models;
  inputs["corrective"] = spec.corrective;
  inputs["mc_base"] = spec.mc_base;
  inputs["E"] = spec.E;
  inputs["nu"] = spec.nu;
  inputs["large_load_scale"] = large_scale;
  j["inputs"] = inputs;
  const nlohmann::json table = table_json(ref.table);
  if (o.large_load) {
    const auto& fs = large_ref.solution;
    j["large_load_reference"] = {{"law", fs.law},
                                 {"load_factor", large_scale},
                                 {"converged", large_ref.converged},
                                 {"final_change", large_ref.final_change},
                                 {"tolerance", large_co.tolerance},
                                 {"max_dofs", large_co.max_dofs},
                                 {"dofs", fs.fem.dofs},
                                 {"degree", fs.fem.degree},
                                 {"refinements", fs.fem.refinements},
                                 {"max_abs_u", fs.fem.max_abs_u},
                                 {"newton_iterations", fs.newton_iterations},
                                 {"load_increments", fs.steps.size()},
                                 {"failed_increments", fs.failures},
                                 {"min_det_F", fs.min_J},
                                 {"initial_load_steps", large_fs.load_steps},
                                 {"newton_rtol", large_fs.newton_rtol},
                                 {"seconds", large_ref_seconds},
                                 {"coarse_mesh", ref_mesh},
                                 {"convergence_table", table_json(large_ref.table, true)}};
  }
  j["reference"] = {{"converged", ref.converged},    {"final_change", ref.final_change},
                    {"tolerance", co.tolerance},     {"dofs", ref.solution.dofs},
                    {"degree", ref.solution.degree}, {"refinements", ref.solution.refinements},
                    {"max_abs_u", ref_max},          {"seconds", ref_seconds},
                    {"coarse_mesh", ref_mesh},       {"convergence_table", table}};
  j["runs"] = runs;
  if (spec.finish) spec.finish(o.out, j);
  write_json(o.out + "/" + spec.name + ".json", j);
  return summary;
}

}  // namespace mssfem::experiments
