// `mssfem simulate`: surface -> bricks -> Baudet MSS -> dragged dynamics -> series,
// skin and pictures.
#include "mssfem/experiments/drivers/simulate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/skin.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "input/parameter_text.hpp"

namespace mssfem::experiments {
namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

std::string fmt(double v, int prec = 4) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

std::string frame_name(const std::string& stem, int i, const std::string& ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%04d", i);
  return stem + buf + ext;
}

/// Path profile p(t): the drag is drag * p(t).
double profile(const std::string& path, double t, double T) {
  if (path == "none") return 1.0;
  if (path == "sine") return std::sin(2 * M_PI * t / T);
  const double s = std::clamp(t / T, 0.0, 1.0);
  if (path == "linear-ramp") return s;
  return s * s * (3 - 2 * s);  // smooth-ramp
}

std::vector<int> nodes_in_boxes(const mesh::HexMesh& m, const std::vector<NodeBox>& boxes,
                                const Eigen::Vector3d& lo, const Eigen::Vector3d& ext, bool relative) {
  std::vector<int> out;
  const double tol = 1e-9 * ext.maxCoeff();
  for (int i = 0; i < m.num_nodes(); ++i) {
    const Eigen::Vector3d p = m.nodes.row(i).transpose();
    for (const auto& b : boxes) {
      const Eigen::Vector3d blo = relative ? Eigen::Vector3d(lo + b.lo.cwiseProduct(ext)) : b.lo;
      const Eigen::Vector3d bhi = relative ? Eigen::Vector3d(lo + b.hi.cwiseProduct(ext)) : b.hi;
      if ((p.array() >= blo.array() - tol).all() && (p.array() <= bhi.array() + tol).all()) {
        out.push_back(i);
        break;
      }
    }
  }
  return out;
}

std::string describe_boxes(const std::vector<NodeBox>& boxes, bool relative) {
  std::ostringstream os;
  for (size_t i = 0; i < boxes.size(); ++i)
    os << (i ? "; " : "") << "[" << boxes[i].lo.transpose() << "] - [" << boxes[i].hi.transpose() << "]";
  os << (relative ? " (fractions of the bounding box)" : " (m)");
  return os.str();
}

/// Max relative change of the distances between the corners of every brick.
double max_distance_change(const mesh::HexMesh& m, const Eigen::MatrixX3d& x) {
  double worst = 0;
  for (int b = 0; b < m.num_bricks(); ++b)
    for (int a = 0; a < 8; ++a)
      for (int c = a + 1; c < 8; ++c) {
        const int i = m.bricks(b, a), j = m.bricks(b, c);
        const double L = (m.nodes.row(i) - m.nodes.row(j)).norm();
        const double l = (x.row(i) - x.row(j)).norm();
        worst = std::max(worst, std::abs(l - L) / L);
      }
  return worst;
}

}  // namespace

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
        while (j < path.size() && (std::isalnum(static_cast<unsigned char>(path[j])) || path[j] == '_')) ++j;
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
  // ---------------------------------------------------------------- validation (no output yet)
  detail::file_name(spec.name, "simulate: Name");
  mesh::validate(spec.material);
  if (!(spec.material.rho > 0))
    throw InputError("simulate: Density = " + fmt(spec.material.rho) + " kg/m^3; dynamics needs rho > 0");
  if (!(spec.scale > 0) || !std::isfinite(spec.scale))
    throw InputError("simulate: Scale = " + fmt(spec.scale) + " must be > 0");
  if (!(spec.brick_size > 0) || !std::isfinite(spec.brick_size))
    throw InputError("simulate: Brick size = " + fmt(spec.brick_size) + " m must be > 0");
  if (!(spec.end_time > 0)) throw InputError("simulate: End time must be > 0 s");
  if (spec.dt < 0) throw InputError("simulate: Time step must be >= 0 s");
  if (spec.path != "none" && !(spec.path_time > 0))
    throw InputError("simulate: Path time must be > 0 s");
  if (spec.path != "none" && spec.path != "sine" && spec.path != "linear-ramp" && spec.path != "smooth-ramp")
    throw InputError("simulate: Path '" + spec.path + "' is unknown (linear-ramp, smooth-ramp, sine, none)");
  if (spec.drive != "displacement" && spec.drive != "force")
    throw InputError("simulate: Drive '" + spec.drive + "' is unknown (displacement, force)");
  if (spec.frames < 2) throw InputError("simulate: Frames must be >= 2");
  if (spec.dragged.empty()) throw InputError("simulate: no Dragged box given");
  mss::Integrator integ = mss::kIntegrators.parse(spec.integrator);
  std::string why_no_render;
  if (spec.render) {
    if (spec.width < 16 || spec.height < 16 || spec.width > 4096 || spec.height > 4096)
      throw InputError("simulate: image size " + std::to_string(spec.width) + "x" +
                       std::to_string(spec.height) + " must be within 16..4096 pixels");
    if (spec.sheet_columns < 1 || spec.sheet_frames < 1)
      throw InputError("simulate: contact sheet columns and frames must be >= 1");
    if (!rendering_available(&why_no_render))
      throw InputError("simulate: cannot render (" + why_no_render + "); install xvfb or set Render = false");
  }
  const std::string src = spec.surface ? std::string("in-memory surface") : spec.surface_file;
  mesh::TriangleSurface surf = spec.surface ? *spec.surface : mesh::read_surface(spec.surface_file);
  surf.vertices *= spec.scale;
  const Eigen::Vector3d lo = surf.vertices.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = surf.vertices.colwise().maxCoeff().transpose();
  const Eigen::Vector3d ext = hi - lo;
  if (spec.brick_size > ext.minCoeff()) {
    std::ostringstream m;
    m << "surface '" << src << "': Brick size " << spec.brick_size
      << " m is larger than the shape (bounding box " << ext.transpose() << " m after Scale "
      << spec.scale << "); use a brick size below " << ext.minCoeff();
    throw InputError(m.str());
  }
  const auto t_vox = Clock::now();
  mesh::VoxelGrid grid;
  try {
    grid = mesh::voxelize(surf, Eigen::Vector3d::Constant(spec.brick_size), &res.surface_report,
                         &res.voxelize);
  } catch (const InputError& e) {
    throw InputError("surface '" + src + "': " + e.what());
  }
  res.voxelize_seconds = seconds_since(t_vox);
  const auto& sr = res.surface_report;
  mesh::HexMesh mesh = mesh::build_hex_mesh(grid);
  res.bricks = mesh.num_bricks();
  res.nodes = mesh.num_nodes();
  prog.note("surface '" + src + "': " + std::to_string(surf.vertices.rows()) + " vertices, " +
            std::to_string(surf.triangles.rows()) + " triangles, " + std::to_string(sr.components) +
            " components, " + std::to_string(sr.boundary_edges) + " boundary edges, " +
            std::to_string(sr.nonmanifold_edges) + " non-manifold edges, enclosed volume " +
            fmt(sr.enclosed_volume) + " m^3");
  prog.note("bricks: " + std::to_string(res.bricks) + " of size " + fmt(spec.brick_size) + " m (grid " +
            std::to_string(grid.n[0]) + "x" + std::to_string(grid.n[1]) + "x" + std::to_string(grid.n[2]) +
            ", volume " + fmt(res.bricks * std::pow(spec.brick_size, 3)) + " m^3), " +
            std::to_string(res.nodes) + " nodes; voxelized in " + fmt(res.voxelize_seconds, 3) + " s");
  const std::vector<int> fixed_nodes = nodes_in_boxes(mesh, spec.fixed, lo, ext, spec.relative_boxes);
  const std::vector<int> dragged_nodes = nodes_in_boxes(mesh, spec.dragged, lo, ext, spec.relative_boxes);
  res.fixed_nodes = static_cast<int>(fixed_nodes.size());
  res.dragged_nodes = static_cast<int>(dragged_nodes.size());
  if (dragged_nodes.empty())
    throw InputError("simulate: the Dragged box " + describe_boxes(spec.dragged, spec.relative_boxes) +
                     " selects no brick node of surface '" + src + "' (bounding box " +
                     fmt(lo.x()) + ".." + fmt(hi.x()) + ", " + fmt(lo.y()) + ".." + fmt(hi.y()) + ", " +
                     fmt(lo.z()) + ".." + fmt(hi.z()) + " m)");
  if (!spec.fixed.empty() && fixed_nodes.empty())
    throw InputError("simulate: the Fixed box " + describe_boxes(spec.fixed, spec.relative_boxes) +
                     " selects no brick node");
  for (int i : dragged_nodes)
    if (std::binary_search(fixed_nodes.begin(), fixed_nodes.end(), i))
      throw InputError("simulate: node " + std::to_string(i) + " at (" +
                       fmt(mesh.nodes(i, 0)) + ", " + fmt(mesh.nodes(i, 1)) + ", " + fmt(mesh.nodes(i, 2)) +
                       ") is both fixed and dragged; make the boxes disjoint");
  mss::ModelOptions mo;
  mo.rule = mss::parse_corrective_rule(spec.corrective);
  auto model = mss::make_model(mesh, spec.material, mo);
  const mesh::SkinBinding skin = mesh::bind_skin(mesh, grid, surf.vertices);
  res.surface_vertices = static_cast<int>(surf.vertices.rows());
  res.extrapolated_vertices = skin.extrapolated;
  res.rest_skin_error = (mesh::skin_positions(mesh, skin, mesh.nodes) - surf.vertices).cwiseAbs().maxCoeff();
  prog.note("skin: " + std::to_string(res.surface_vertices) + " vertices bound, " +
            std::to_string(skin.extrapolated) + " outside every brick (extrapolated, up to " +
            fmt(skin.max_outside) + " m); rest error " + fmt(res.rest_skin_error) + " m");

  // Prescribed DOFs: fixed nodes (u = 0) and, for a displacement drive, the dragged nodes.
  const bool disp_drive = spec.drive == "displacement";
  std::vector<std::pair<int, int>> pres;  // dof, 0 fixed / 1 dragged
  for (int i : fixed_nodes)
    for (int c = 0; c < 3; ++c) pres.push_back({3 * i + c, 0});
  if (disp_drive)
    for (int i : dragged_nodes)
      for (int c = 0; c < 3; ++c) pres.push_back({3 * i + c, 1});
  std::sort(pres.begin(), pres.end());
  mss::PrescribedMotion motion;
  for (const auto& [d, kind] : pres) motion.dofs.push_back(d);
  const Eigen::Vector3d drag = spec.drag;
  const std::string path = spec.path;
  const double T = spec.path_time;
  motion.displacement = [pres, drag, path, T](double t) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(pres.size()));
    const double p = profile(path, t, T);
    for (size_t k = 0; k < pres.size(); ++k)
      if (pres[k].second == 1) u(static_cast<Eigen::Index>(k)) = p * drag(pres[k].first % 3);
    return u;
  };
  const int ndof = model->num_dofs();
  Eigen::VectorXd f_static = Eigen::VectorXd::Zero(ndof);
  for (int i = 0; i < model->num_nodes(); ++i)
    f_static.segment<3>(3 * i) = model->masses()(i) * spec.gravity;
  std::function<Eigen::VectorXd(double)> load = [f_static](double) { return f_static; };
  if (!disp_drive) {
    const Eigen::Vector3d per_node = drag / static_cast<double>(dragged_nodes.size());
    load = [f_static, dragged_nodes, per_node, path, T](double t) {
      Eigen::VectorXd f = f_static;
      const double p = profile(path, t, T);
      for (int i : dragged_nodes) f.segment<3>(3 * i) += p * per_node;
      return f;
    };
  }
  if (motion.dofs.empty() && spec.gravity.norm() > 0)
    throw InputError("simulate: gravity with no fixed node: the body falls freely; add a Fixed box");
  mss::DynamicsOptions dopt;
  dopt.integrator = integ;
  dopt.lattice_stepper = true;
  dopt.newton_roundoff_floor = true;
  dopt.alpha = spec.alpha;
  dopt.beta = spec.beta;
  dopt.newton_rtol = spec.newton_rtol;
  std::vector<int> all_fixed = motion.dofs;
  res.stable_dt = mss::stable_time_step(*model, all_fixed, spec.alpha, spec.beta);
  double dt = spec.dt;
  if (dt == 0) {
    if (integ == mss::Integrator::implicit_euler)
      throw InputError("simulate: implicit Euler needs Time step > 0");
    dt = 0.9 * res.stable_dt;
  }
  if (integ != mss::Integrator::implicit_euler && dt > res.stable_dt)
    throw InputError("simulate: Time step " + fmt(dt) + " s exceeds the stable explicit step " +
                     fmt(res.stable_dt) + " s; use Time step <= " + fmt(res.stable_dt) +
                     " (or 0 for automatic) or Integrator = implicit_euler");
  const int steps = checked_count(spec.end_time / dt, "simulate: steps = End time " +
                                                         fmt(spec.end_time) + " s / Time step " +
                                                         fmt(dt) + " s");
  dopt.dt = dt;
  dopt.steps = steps;
  res.dt = dt;
  res.steps = steps;
  const int every = std::max(1, static_cast<int>(std::round(static_cast<double>(steps) / (spec.frames - 1))));
  prog.note("model: Baudet, corrective '" + spec.corrective + "', E = " + fmt(spec.material.E) +
            " Pa, nu = " + fmt(spec.material.nu) + ", rho = " + fmt(spec.material.rho) +
            " kg/m^3; " + std::to_string(fixed_nodes.size()) + " fixed, " +
            std::to_string(dragged_nodes.size()) + " dragged nodes (" + spec.drive + ", " + path +
            "); " + spec.integrator + ", dt = " + fmt(dt) + " s (stable explicit " + fmt(res.stable_dt) +
            " s), " + std::to_string(steps) + " steps, a frame every " + std::to_string(every));

  // ---------------------------------------------------------------- outputs
  const std::filesystem::path out = std::filesystem::path(out_root) / spec.name;
  res.out_dir = out.string();
  std::filesystem::create_directories(out / "series");
  if (spec.render) std::filesystem::create_directories(out / "frames");
  std::vector<std::pair<double, std::string>> brick_pvd, skin_pvd;
  CsvTable energy_csv({"step", "time", "kinetic", "spring_energy", "total_energy", "drive_work",
                       "dissipated", "balance_error", "newton_iterations", "max_displacement"});
  Eigen::MatrixXd fixed_flag = Eigen::MatrixXd::Zero(mesh.num_nodes(), 1);
  for (int i : fixed_nodes) fixed_flag(i, 0) = 1;
  for (int i : dragged_nodes) fixed_flag(i, 0) = 2;
  RenderScene scene;
  scene.surface = &surf;
  double e0 = 0, emax = 0, balance_max = 0;
  auto t_sim = Clock::now();
  auto last_note = Clock::now();
  int frame = 0;
  dopt.callback = [&](const mss::DynamicsState& st) {
    if (st.step == 0) e0 = st.total_energy;
    double umax = 0;  // no per-step copies of the state: only frames need X and U
    for (Eigen::Index i = 0; i < mesh.nodes.rows(); ++i)
      umax = std::max(umax, (st.x->segment<3>(3 * i) - mesh.nodes.row(i).transpose()).norm());
    res.max_displacement = std::max(res.max_displacement, umax);
    const double balance = st.total_energy - e0 - st.drive_work + st.dissipated;
    emax = std::max({emax, std::abs(st.total_energy), std::abs(st.drive_work), st.kinetic + st.spring_energy});
    balance_max = std::max(balance_max, std::abs(balance));
    res.total_energy.push_back(st.total_energy);
    energy_csv.add({static_cast<long long>(st.step), st.time, st.kinetic, st.spring_energy, st.total_energy,
                    st.drive_work, st.dissipated, balance, static_cast<long long>(st.newton_iterations), umax});
    const bool is_frame = st.step % every == 0 || st.step == steps;
    if (is_frame) {
      const Eigen::MatrixX3d X = mss::unflatten(*st.x);
      const Eigen::MatrixX3d U = X - mesh.nodes;
      const Eigen::MatrixX3d S = mesh::skin_positions(mesh, skin, X);
      const Eigen::MatrixX3d SU = S - surf.vertices;
      if (spec.write_series) {
        const std::string bn = frame_name("series/bricks", frame, ".vtu");
        const std::string sn = frame_name("series/skin", frame, ".vtp");
        mesh::write_vtu((out / bn).string(), mesh,
                        {{"displacement", U}, {"velocity", mss::unflatten(*st.v)}, {"set", fixed_flag}}, {}, &X);
        mesh::write_vtp((out / sn).string(), surf, {{"displacement", SU}}, &S);
        brick_pvd.push_back({st.time, bn});
        skin_pvd.push_back({st.time, sn});
      }
      res.max_distance_change.push_back(max_distance_change(mesh, X));
      res.node_frames.push_back(X);
      if (spec.render) {
        scene.positions.push_back(S);
        scene.scalar.push_back(SU.rowwise().norm());
        scene.times.push_back(st.time);
        Eigen::MatrixX3d mf(fixed_nodes.size(), 3), md(dragged_nodes.size(), 3);
        for (size_t k = 0; k < fixed_nodes.size(); ++k) mf.row(static_cast<Eigen::Index>(k)) = X.row(fixed_nodes[k]);
        for (size_t k = 0; k < dragged_nodes.size(); ++k) md.row(static_cast<Eigen::Index>(k)) = X.row(dragged_nodes[k]);
        scene.marker_points[0].push_back(mf);
        scene.marker_points[1].push_back(md);
      }
      ++frame;
    }
    if (st.step == steps || seconds_since(last_note) > 2.0 || st.step == 0) {
      last_note = Clock::now();
      const double el = seconds_since(t_sim);
      prog.note("t = " + fmt(st.time) + "/" + fmt(steps * dt) + " s, step " + std::to_string(st.step) +
                "/" + std::to_string(steps) + ", " + fmt(el > 0 ? st.step / el : 0.0, 3) +
                " steps/s, E = " + fmt(st.total_energy) + " J (kinetic " + fmt(st.kinetic) +
                ", spring " + fmt(st.spring_energy) + ", drive work " + fmt(st.drive_work) +
                ", dissipated " + fmt(st.dissipated) + "), max |u| = " + fmt(umax) + " m");
    }
    return true;
  };
  const mss::DynamicsResult dr = mss::simulate(*model, {motion, {{}, load}, {}, {}}, dopt);
  res.simulate_seconds = seconds_since(t_sim);
  res.steps_per_second = dr.steps / std::max(res.simulate_seconds, 1e-9);
  res.frames = frame;
  res.energy_drift = emax > 0 ? balance_max / emax : 0.0;
  if (spec.write_series) {
    mesh::write_pvd((out / "bricks.pvd").string(), brick_pvd);
    mesh::write_pvd((out / "skin.pvd").string(), skin_pvd);
  }
  energy_csv.write((out / (spec.name + "_energy.csv")).string());
  prog.note("dynamics: " + std::to_string(dr.steps) + " steps in " + fmt(res.simulate_seconds, 3) + " s (" +
            fmt(res.steps_per_second, 3) + " steps/s), " + std::to_string(dr.newton_iterations) +
            " Newton iterations, " + std::to_string(dr.factorizations) + " factorizations (" +
            dr.linear_solver + (dr.lattice_stepper ? ", lattice stepper" : "") + "), energy balance error " + fmt(res.energy_drift, 3) + " of max |E|");
  if (spec.render) {
    const auto t_r = Clock::now();
    double smax = 0;
    for (const auto& s : scene.scalar) smax = std::max(smax, s.maxCoeff());
    scene.scalar_max = smax > 0 ? smax : 1.0;
    scene.width = spec.width;
    scene.height = spec.height;
    scene.camera_direction = spec.camera_direction;
    scene.view_up = spec.view_up;
    scene.title = spec.name;
    std::vector<std::string> pngs;
    for (int i = 0; i < frame; ++i) pngs.push_back((out / frame_name("frames/frame", i, ".png")).string());
    std::vector<int> sheet;
    const int ns = std::min(spec.sheet_frames, frame);
    for (int k = 0; k < ns; ++k)
      sheet.push_back(ns == 1 ? frame - 1 : static_cast<int>(std::lround(k * (frame - 1.0) / (ns - 1))));
    render_frames(scene, pngs, (out / (spec.name + "_contact_sheet.png")).string(), sheet, spec.sheet_columns);
    res.render_seconds = seconds_since(t_r);
    prog.note("rendered " + std::to_string(frame) + " frames and the contact sheet in " +
              fmt(res.render_seconds, 3) + " s");
  }
  res.total_seconds = seconds_since(t_start);
  nlohmann::json j = run_record("simulate");
  j["inputs"] = {{"name", spec.name}, {"surface", src}, {"scale", spec.scale}, {"brick_size", spec.brick_size},
                 {"E", spec.material.E}, {"nu", spec.material.nu}, {"rho", spec.material.rho},
                 {"corrective", spec.corrective}, {"drive", spec.drive},
                 {"drag", {drag.x(), drag.y(), drag.z()}}, {"path", path}, {"path_time", T},
                 {"integrator", spec.integrator}, {"end_time", spec.end_time}, {"dt", dt},
                 {"alpha", spec.alpha}, {"beta", spec.beta}, {"newton_rtol", spec.newton_rtol},
                 {"gravity", {spec.gravity.x(), spec.gravity.y(), spec.gravity.z()}},
                 {"fixed_boxes", describe_boxes(spec.fixed, spec.relative_boxes)},
                 {"dragged_boxes", describe_boxes(spec.dragged, spec.relative_boxes)}};
  j["surface"] = {{"vertices", surf.vertices.rows()}, {"triangles", surf.triangles.rows()},
                  {"components", sr.components}, {"boundary_edges", sr.boundary_edges},
                  {"nonmanifold_edges", sr.nonmanifold_edges}, {"enclosed_volume", sr.enclosed_volume}};
  j["voxelize"] = {{"cells", res.voxelize.cells},
                   {"near_half_cells", res.voxelize.near_half_cells},
                   {"brute_force_cells", res.voxelize.brute_force_cells},
                   {"exact_evaluations", res.voxelize.exact_evaluations},
                   {"far_evaluations", res.voxelize.far_evaluations},
                   {"tree_nodes", res.voxelize.tree_nodes}, {"threads", res.voxelize.threads},
                   {"seconds", res.voxelize.seconds}};
  j["mesh"] = {{"bricks", res.bricks}, {"nodes", res.nodes}, {"grid", {grid.n[0], grid.n[1], grid.n[2]}},
               {"brick_volume", res.bricks * std::pow(spec.brick_size, 3)},
               {"fixed_nodes", res.fixed_nodes}, {"dragged_nodes", res.dragged_nodes},
               {"skin_extrapolated_vertices", skin.extrapolated}, {"skin_rest_error", res.rest_skin_error}};
  j["run"] = {{"steps", dr.steps}, {"dt", dt}, {"stable_explicit_dt", res.stable_dt},
              {"newton_iterations", dr.newton_iterations}, {"factorizations", dr.factorizations},
              {"linear_solver", dr.linear_solver},
              {"explicit_steps", dr.lattice_stepper ? "lattice structure of arrays" : "flat"},
              {"frames", frame},
              {"energy_balance_error", res.energy_drift}, {"max_displacement", res.max_displacement},
              {"drive_work", dr.drive_work}, {"dissipated", dr.dissipated},
              {"seconds", {{"voxelize", res.voxelize_seconds}, {"dynamics", res.simulate_seconds},
                           {"render", res.render_seconds}, {"total", res.total_seconds}}},
              {"steps_per_second", res.steps_per_second}};
  write_json((out / (spec.name + ".json")).string(), j);
  prog.note("wrote " + spec.name + " in " + fmt(res.total_seconds, 3) + " s");
  return res;
}

}  // namespace mssfem::experiments
