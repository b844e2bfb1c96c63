// `mssfem simulate`: surface -> bricks -> a registered model -> dragged dynamics -> series, skin
// and pictures, in phases: the spec's checks, the body, its node sets, the model, the skin, the
// motion, then the steps (simulate_frames.cpp writes them).
#include "mssfem/experiments/drivers/simulate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "drivers/simulate_run.hpp"
#include "input/parameter_text.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

using namespace simulate_run;

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& x : v) out += (out.empty() ? "" : ", ") + x;
  return out;
}

bool is_explicit(mss::Integrator i) {
  return i == mss::Integrator::velocity_verlet || i == mss::Integrator::symplectic_euler;
}

/// Everything the spec alone decides, before any file is read.
void check_spec(const SimulateSpec& spec) {
  detail::file_name(spec.name, "simulate: Name");
  mesh::validate(spec.material);
  if (!(spec.material.rho > 0))
    throw InputError("simulate: Density = " + fmt(spec.material.rho) +
                     " kg/m^3; dynamics needs rho > 0");
  if (!(spec.scale > 0) || !std::isfinite(spec.scale))
    throw InputError("simulate: Scale = " + fmt(spec.scale) + " must be > 0");
  if (!(spec.brick_size > 0) || !std::isfinite(spec.brick_size))
    throw InputError("simulate: Brick size = " + fmt(spec.brick_size) + " m must be > 0");
  if (!(spec.end_time > 0)) throw InputError("simulate: End time must be > 0 s");
  if (spec.dt < 0) throw InputError("simulate: Time step must be >= 0 s");
  if (spec.path != LoadPath::none && !(spec.path_time > 0))
    throw InputError("simulate: Path time must be > 0 s");
  if (spec.frames < 2) throw InputError("simulate: Frames must be >= 2");
  if (spec.dragged.empty()) throw InputError("simulate: no Dragged box given");
  const std::vector<std::string> models = simulate_models();
  if (std::find(models.begin(), models.end(), spec.model) == models.end())
    throw InputError("simulate: Model '" + spec.model + "' cannot be set in motion; the models " +
                     "with a force model are " + join(models));
  if (spec.render) {
    if (spec.width < 16 || spec.height < 16 || spec.width > 4096 || spec.height > 4096)
      throw InputError("simulate: image size " + std::to_string(spec.width) + "x" +
                       std::to_string(spec.height) + " must be within 16..4096 pixels");
    if (spec.sheet_columns < 1 || spec.sheet_frames < 1)
      throw InputError("simulate: contact sheet columns and frames must be >= 1");
    std::string why_no_render;
    if (!rendering_available(&why_no_render))
      throw InputError("simulate: cannot render (" + why_no_render +
                       "); install xvfb or set Render = false");
  }
}

/// The surface read, scaled and voxelized into bricks of the spec's size.
Body voxelize_body(const SimulateSpec& spec, SimulateResult& res, Progress& prog) {
  Body b;
  b.source = spec.surface ? std::string("in-memory surface") : spec.surface_file;
  b.surface = spec.surface ? *spec.surface : mesh::read_surface(spec.surface_file);
  b.surface.vertices *= spec.scale;
  b.lo = b.surface.vertices.colwise().minCoeff().transpose();
  b.hi = b.surface.vertices.colwise().maxCoeff().transpose();
  b.ext = b.hi - b.lo;
  if (spec.brick_size > b.ext.minCoeff()) {
    std::ostringstream m;
    m << "surface '" << b.source << "': Brick size " << spec.brick_size
      << " m is larger than the shape (bounding box " << b.ext.transpose() << " m after Scale "
      << spec.scale << "); use a brick size below " << b.ext.minCoeff();
    throw InputError(m.str());
  }
  const auto t_vox = Clock::now();
  try {
    b.grid = mesh::voxelize(b.surface, Eigen::Vector3d::Constant(spec.brick_size),
                            &res.surface_report, &res.voxelize);
  } catch (const InputError& e) {
    throw InputError("surface '" + b.source + "': " + e.what());
  }
  res.voxelize_seconds = seconds_since(t_vox);
  const auto& sr = res.surface_report;
  b.mesh = mesh::build_hex_mesh(b.grid);
  res.bricks = b.mesh.num_bricks();
  res.nodes = b.mesh.num_nodes();
  prog.note("surface '" + b.source + "': " + std::to_string(b.surface.vertices.rows()) +
            " vertices, " + std::to_string(b.surface.triangles.rows()) + " triangles, " +
            std::to_string(sr.components) + " components, " + std::to_string(sr.boundary_edges) +
            " boundary edges, " + std::to_string(sr.nonmanifold_edges) +
            " non-manifold edges, enclosed volume " + fmt(sr.enclosed_volume) + " m^3");
  prog.note("bricks: " + std::to_string(res.bricks) + " of size " + fmt(spec.brick_size) +
            " m (grid " + std::to_string(b.grid.n[0]) + "x" + std::to_string(b.grid.n[1]) + "x" +
            std::to_string(b.grid.n[2]) + ", volume " +
            fmt(res.bricks * std::pow(spec.brick_size, 3)) + " m^3), " + std::to_string(res.nodes) +
            " nodes; voxelized in " + fmt(res.voxelize_seconds, 3) + " s");
  return b;
}

std::vector<int> nodes_in_boxes(const Body& body, const std::vector<NodeBox>& boxes,
                                bool relative) {
  std::vector<int> out;
  const double tol = 1e-9 * body.ext.maxCoeff();
  for (int i = 0; i < body.mesh.num_nodes(); ++i) {
    const Eigen::Vector3d p = body.mesh.nodes.row(i).transpose();
    for (const auto& b : boxes) {
      const Eigen::Vector3d blo =
          relative ? Eigen::Vector3d(body.lo + b.lo.cwiseProduct(body.ext)) : b.lo;
      const Eigen::Vector3d bhi =
          relative ? Eigen::Vector3d(body.lo + b.hi.cwiseProduct(body.ext)) : b.hi;
      if ((p.array() >= blo.array() - tol).all() && (p.array() <= bhi.array() + tol).all()) {
        out.push_back(i);
        break;
      }
    }
  }
  return out;
}

/// The fixed and dragged nodes; refuses empty and overlapping selections.
NodeSets select_nodes(const SimulateSpec& spec, const Body& body, SimulateResult& res) {
  NodeSets s{nodes_in_boxes(body, spec.fixed, spec.relative_boxes),
             nodes_in_boxes(body, spec.dragged, spec.relative_boxes)};
  res.fixed_nodes = static_cast<int>(s.fixed.size());
  res.dragged_nodes = static_cast<int>(s.dragged.size());
  const Eigen::Vector3d &lo = body.lo, &hi = body.hi;
  if (s.dragged.empty())
    throw InputError("simulate: the Dragged box " +
                     describe_boxes(spec.dragged, spec.relative_boxes) +
                     " selects no brick node of surface '" + body.source + "' (bounding box " +
                     fmt(lo.x()) + ".." + fmt(hi.x()) + ", " + fmt(lo.y()) + ".." + fmt(hi.y()) +
                     ", " + fmt(lo.z()) + ".." + fmt(hi.z()) + " m)");
  if (!spec.fixed.empty() && s.fixed.empty())
    throw InputError("simulate: the Fixed box " + describe_boxes(spec.fixed, spec.relative_boxes) +
                     " selects no brick node");
  const auto& n = body.mesh.nodes;
  for (int i : s.dragged)
    if (std::binary_search(s.fixed.begin(), s.fixed.end(), i))
      throw InputError("simulate: node " + std::to_string(i) + " at (" + fmt(n(i, 0)) + ", " +
                       fmt(n(i, 1)) + ", " + fmt(n(i, 2)) +
                       ") is both fixed and dragged; make the boxes disjoint");
  return s;
}

/// The skin bound to the bricks, and its rest error.
mesh::SkinBinding bind_skin(const Body& body, SimulateResult& res, Progress& prog) {
  mesh::SkinBinding skin = mesh::bind_skin(body.mesh, body.grid, body.surface.vertices);
  res.surface_vertices = static_cast<int>(body.surface.vertices.rows());
  res.extrapolated_vertices = skin.extrapolated;
  res.rest_skin_error =
      (mesh::skin_positions(body.mesh, skin, body.mesh.nodes) - body.surface.vertices)
          .cwiseAbs()
          .maxCoeff();
  prog.note("skin: " + std::to_string(res.surface_vertices) + " vertices bound, " +
            std::to_string(skin.extrapolated) + " outside every brick (extrapolated, up to " +
            fmt(skin.max_outside) + " m); rest error " + fmt(res.rest_skin_error) + " m");
  return skin;
}

/// The DOFs driven (fixed nodes held, dragged ones moved along Drag x p(t) by a displacement
/// drive) and the load (gravity on the lumped masses, plus Drag x p(t) shared by the dragged
/// nodes of a force drive).
mss::DynamicsProblem driven_problem(const SimulateSpec& spec, const NodeSets& sets,
                                    const mss::ForceModel& model) {
  const bool disp_drive = spec.drive == Drive::displacement;
  std::vector<std::pair<int, int>> pres;  // dof, 0 fixed / 1 dragged
  for (int i : sets.fixed)
    for (int c = 0; c < 3; ++c) pres.push_back({3 * i + c, 0});
  if (disp_drive)
    for (int i : sets.dragged)
      for (int c = 0; c < 3; ++c) pres.push_back({3 * i + c, 1});
  std::sort(pres.begin(), pres.end());
  mss::DynamicsProblem dp;
  for (const auto& [d, kind] : pres) dp.prescribed.dofs.push_back(d);
  const Eigen::Vector3d drag = spec.drag;
  const LoadPath path = spec.path;
  const double T = spec.path_time;
  dp.prescribed.displacement = [pres, drag, path, T](double t) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(pres.size()));
    const double p = path_profile(path, t, T);
    for (size_t k = 0; k < pres.size(); ++k)
      if (pres[k].second == 1) u(static_cast<Eigen::Index>(k)) = p * drag(pres[k].first % 3);
    return u;
  };
  Eigen::VectorXd f_static = Eigen::VectorXd::Zero(model.num_dofs());
  for (int i = 0; i < model.num_nodes(); ++i)
    f_static.segment<3>(3 * i) = model.masses()(i) * spec.gravity;
  dp.load.of_time = [f_static](double) { return f_static; };
  if (!disp_drive) {
    const Eigen::Vector3d per_node = drag / static_cast<double>(sets.dragged.size());
    dp.load.of_time = [f_static, dragged = sets.dragged, per_node, path, T](double t) {
      Eigen::VectorXd f = f_static;
      const double p = path_profile(path, t, T);
      for (int i : dragged) f.segment<3>(3 * i) += p * per_node;
      return f;
    };
  }
  if (dp.prescribed.dofs.empty() && spec.gravity.norm() > 0)
    throw InputError(
        "simulate: gravity with no fixed node: the body falls freely; add a Fixed box");
  return dp;
}

/// The integrator's options: the time step (0: 0.9 of the stable explicit one), the steps and
/// the frame spacing.
Motion set_in_motion(const SimulateSpec& spec, const NodeSets& sets, mss::ForceModel& model,
                     SimulateResult& res, Progress& prog) {
  Motion m;
  m.problem = driven_problem(spec, sets, model);
  mss::DynamicsOptions& o = m.options;
  o.integrator = spec.integrator;
  o.lattice_stepper = true;
  o.newton_roundoff_floor = true;
  o.alpha = spec.alpha;
  o.beta = spec.beta;
  o.newton_rtol = spec.newton_rtol;
  const char* integrator = mss::kIntegrators.name(spec.integrator);
  res.stable_dt = mss::stable_time_step(model, m.problem.prescribed.dofs, spec.alpha, spec.beta);
  double dt = spec.dt;
  if (dt == 0) {
    if (!is_explicit(spec.integrator))
      throw InputError(std::string("simulate: Integrator ") + integrator + " needs Time step > 0");
    dt = 0.9 * res.stable_dt;
  }
  if (is_explicit(spec.integrator) && dt > res.stable_dt)
    throw InputError("simulate: Time step " + fmt(dt) + " s exceeds the stable explicit step " +
                     fmt(res.stable_dt) + " s; use Time step <= " + fmt(res.stable_dt) +
                     " (or 0 for automatic) or Integrator = implicit_euler");
  const int steps =
      checked_count(spec.end_time / dt, "simulate: steps = End time " + fmt(spec.end_time) +
                                            " s / Time step " + fmt(dt) + " s");
  o.dt = dt;
  o.steps = steps;
  res.dt = dt;
  res.steps = steps;
  m.every =
      std::max(1, static_cast<int>(std::round(static_cast<double>(steps) / (spec.frames - 1))));
  const models::ModelEntry& entry = registry::model_registry().at(spec.model);
  prog.note("model: " + spec.model + " " + spec.settings.json(entry.options).dump() +
            ", E = " + fmt(spec.material.E) + " Pa, nu = " + fmt(spec.material.nu) +
            ", rho = " + fmt(spec.material.rho) + " kg/m^3; " + std::to_string(sets.fixed.size()) +
            " fixed, " + std::to_string(sets.dragged.size()) + " dragged nodes (" +
            kDrives.name(spec.drive) + ", " + kLoadPaths.name(spec.path) + "); " + integrator +
            ", dt = " + fmt(dt) + " s (stable explicit " + fmt(res.stable_dt) + " s), " +
            std::to_string(steps) + " steps, a frame every " + std::to_string(m.every));
  return m;
}

}  // namespace

double path_profile(LoadPath path, double t, double T) {
  switch (path) {
    case LoadPath::none:
      return 1.0;
    case LoadPath::sine:
      return std::sin(2 * M_PI * t / T);
    case LoadPath::linear_ramp:
      return std::clamp(t / T, 0.0, 1.0);
    case LoadPath::smooth_ramp:
      break;
  }
  const double s = std::clamp(t / T, 0.0, 1.0);
  return s * s * (3 - 2 * s);
}

std::vector<std::string> simulate_models() {
  std::vector<std::string> out;
  const models::Registry& r = registry::model_registry();
  for (const std::string& name : r.names())
    if (r.at(name).make) out.push_back(name);
  return out;
}

std::string expand_path(const std::string& path) {
  std::string out;
  for (size_t i = 0; i < path.size();) {
    if (path[i] == '~' && i == 0 && (path.size() == 1 || path[1] == '/')) {
      const char* home = std::getenv("HOME");
      out += home ? home : "";
      ++i;
    } else if (path[i] == '$' && i + 1 < path.size()) {
      size_t j = i + 1;
      std::string var;
      if (path[j] == '{') {
        const size_t close = path.find('}', j);
        if (close == std::string::npos) throw InputError("path '" + path + "': unterminated ${");
        var = path.substr(j + 1, close - j - 1);
        j = close + 1;
      } else {
        while (j < path.size() &&
               (std::isalnum(static_cast<unsigned char>(path[j])) || path[j] == '_'))
          ++j;
        var = path.substr(i + 1, j - i - 1);
      }
      const char* val = std::getenv(var.c_str());
      if (val && *val) {
        out += val;
      } else if (var == "MSSFEM_DATA") {
        const char* home = std::getenv("HOME");
        out += std::string(home ? home : "") + "/.cache/mssfem";
      } else if (var == "HOME") {
        out += "";
      } else {
        throw InputError("path '" + path + "': environment variable " + var + " is not set");
      }
      i = j;
    } else {
      out += path[i++];
    }
  }
  return out;
}

SimulateResult run_simulation(const SimulateSpec& spec, const std::string& out_root) {
  const auto t_start = Clock::now();
  SimulateResult res;
  Progress prog("simulate " + spec.name, 0);
  // Validation: nothing is written before the model and the motion are known to be admissible.
  check_spec(spec);
  const Body body = voxelize_body(spec, res, prog);
  const NodeSets sets = select_nodes(spec, body, res);
  mesh::Problem problem;
  problem.mesh = body.mesh;
  problem.material = spec.material;
  const std::unique_ptr<mss::ForceModel> model =
      registry::model_registry().build(spec.model, problem, spec.settings);
  const mesh::SkinBinding skin = bind_skin(body, res, prog);
  Motion motion = set_in_motion(spec, sets, *model, res, prog);

  const std::filesystem::path out = std::filesystem::path(out_root) / spec.name;
  res.out_dir = out.string();
  FrameWriter writer(spec, body, sets, skin, out, motion.every, res, prog);
  motion.options.callback = [&writer](const mss::DynamicsState& st) { return writer.step(st); };
  const mss::DynamicsResult dr = mss::simulate(*model, motion.problem, motion.options);
  writer.finish(dr);
  if (spec.render) writer.render();
  res.total_seconds = seconds_since(t_start);
  write_record(spec, body, dr, skin, res, out);
  prog.note("wrote " + spec.name + " in " + fmt(res.total_seconds, 3) + " s");
  return res;
}

}  // namespace mssfem::experiments
