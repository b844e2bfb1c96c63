// What `mssfem simulate` writes of its motion (simulate_run.hpp): per step the energy table and
// the maxima, per frame the .vtu/.vtp series and the positions rendered, at the end the .pvd
// series, the PNG frames with their contact sheet and the record.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>

#include "drivers/simulate_run.hpp"
#include "mssfem/mesh/vtk_io.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments::simulate_run {
namespace {

std::string frame_name(const std::string& stem, int i, const std::string& ext) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "_%04d", i);
  return stem + buf + ext;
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

/// The rows of X at `nodes`.
Eigen::MatrixX3d rows(const Eigen::MatrixX3d& X, const std::vector<int>& nodes) {
  Eigen::MatrixX3d out(nodes.size(), 3);
  for (size_t k = 0; k < nodes.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = X.row(nodes[k]);
  return out;
}

}  // namespace

std::string fmt(double v, int prec) {
  std::ostringstream os;
  os.precision(prec);
  os << v;
  return os.str();
}

std::string describe_boxes(const std::vector<NodeBox>& boxes, bool relative) {
  std::ostringstream os;
  for (size_t i = 0; i < boxes.size(); ++i)
    os << (i ? "; " : "") << "[" << boxes[i].lo.transpose() << "] - [" << boxes[i].hi.transpose()
       << "]";
  os << (relative ? " (fractions of the bounding box)" : " (m)");
  return os.str();
}

FrameWriter::FrameWriter(const SimulateSpec& spec, const Body& body, const NodeSets& sets,
                         const mesh::SkinBinding& skin, const std::filesystem::path& out, int every,
                         SimulateResult& res, Progress& prog)
    : spec_(spec),
      body_(body),
      sets_(sets),
      skin_(skin),
      out_(out),
      every_(every),
      steps_(res.steps),
      res_(res),
      prog_(prog),
      energy_csv_({"step", "time", "kinetic", "spring_energy", "total_energy", "drive_work",
                   "dissipated", "balance_error", "newton_iterations", "max_displacement"}),
      set_flag_(Eigen::MatrixXd::Zero(body.mesh.num_nodes(), 1)) {
  std::filesystem::create_directories(out / "series");
  if (spec.render) std::filesystem::create_directories(out / "frames");
  for (int i : sets.fixed) set_flag_(i, 0) = 1;
  for (int i : sets.dragged) set_flag_(i, 0) = 2;
  scene_.surface = &body.surface;
}

bool FrameWriter::step(const mss::DynamicsState& st) {
  if (st.step == 0) e0_ = st.total_energy;
  const mesh::HexMesh& mesh = body_.mesh;
  double umax = 0;  // no per-step copies of the state: only frames need X and U
  for (Eigen::Index i = 0; i < mesh.nodes.rows(); ++i)
    umax = std::max(umax, (st.x->segment<3>(3 * i) - mesh.nodes.row(i).transpose()).norm());
  res_.max_displacement = std::max(res_.max_displacement, umax);
  const double balance = st.total_energy - e0_ - st.drive_work + st.dissipated;
  emax_ = std::max(
      {emax_, std::abs(st.total_energy), std::abs(st.drive_work), st.kinetic + st.spring_energy});
  balance_max_ = std::max(balance_max_, std::abs(balance));
  res_.total_energy.push_back(st.total_energy);
  energy_csv_.add({static_cast<long long>(st.step), st.time, st.kinetic, st.spring_energy,
                   st.total_energy, st.drive_work, st.dissipated, balance,
                   static_cast<long long>(st.newton_iterations), umax});
  if (st.step % every_ == 0 || st.step == steps_) write_frame(st);
  if (st.step == steps_ || seconds_since(last_note_) > 2.0 || st.step == 0) note(st, umax);
  return true;
}

void FrameWriter::write_frame(const mss::DynamicsState& st) {
  const mesh::HexMesh& mesh = body_.mesh;
  const Eigen::MatrixX3d X = mss::unflatten(*st.x);
  const Eigen::MatrixX3d U = X - mesh.nodes;
  const Eigen::MatrixX3d S = mesh::skin_positions(mesh, skin_, X);
  const Eigen::MatrixX3d SU = S - body_.surface.vertices;
  if (spec_.write_series) {
    const std::string bn = frame_name("series/bricks", frame_, ".vtu");
    const std::string sn = frame_name("series/skin", frame_, ".vtp");
    mesh::write_vtu((out_ / bn).string(), mesh,
                    {{"displacement", U}, {"velocity", mss::unflatten(*st.v)}, {"set", set_flag_}},
                    {}, &X);
    mesh::write_vtp((out_ / sn).string(), body_.surface, {{"displacement", SU}}, &S);
    brick_pvd_.push_back({st.time, bn});
    skin_pvd_.push_back({st.time, sn});
  }
  res_.max_distance_change.push_back(max_distance_change(mesh, X));
  res_.node_frames.push_back(X);
  if (spec_.render) {
    scene_.positions.push_back(S);
    scene_.scalar.push_back(SU.rowwise().norm());
    scene_.times.push_back(st.time);
    scene_.marker_points[0].push_back(rows(X, sets_.fixed));
    scene_.marker_points[1].push_back(rows(X, sets_.dragged));
  }
  ++frame_;
}

void FrameWriter::note(const mss::DynamicsState& st, double umax) {
  last_note_ = Clock::now();
  const double el = seconds_since(t_sim_);
  prog_.note("t = " + fmt(st.time) + "/" + fmt(steps_ * res_.dt) + " s, step " +
             std::to_string(st.step) + "/" + std::to_string(steps_) + ", " +
             fmt(el > 0 ? st.step / el : 0.0, 3) + " steps/s, E = " + fmt(st.total_energy) +
             " J (kinetic " + fmt(st.kinetic) + ", spring " + fmt(st.spring_energy) +
             ", drive work " + fmt(st.drive_work) + ", dissipated " + fmt(st.dissipated) +
             "), max |u| = " + fmt(umax) + " m");
}

void FrameWriter::finish(const mss::DynamicsResult& dr) {
  res_.simulate_seconds = seconds_since(t_sim_);
  res_.steps_per_second = dr.steps / std::max(res_.simulate_seconds, 1e-9);
  res_.frames = frame_;
  res_.energy_drift = emax_ > 0 ? balance_max_ / emax_ : 0.0;
  if (spec_.write_series) {
    mesh::write_pvd((out_ / "bricks.pvd").string(), brick_pvd_);
    mesh::write_pvd((out_ / "skin.pvd").string(), skin_pvd_);
  }
  energy_csv_.write((out_ / (spec_.name + "_energy.csv")).string());
  prog_.note("dynamics: " + std::to_string(dr.steps) + " steps in " +
             fmt(res_.simulate_seconds, 3) + " s (" + fmt(res_.steps_per_second, 3) +
             " steps/s), " + std::to_string(dr.newton_iterations) + " Newton iterations, " +
             std::to_string(dr.factorizations) + " factorizations (" + dr.linear_solver +
             (dr.lattice_stepper ? ", lattice stepper" : "") + "), energy balance error " +
             fmt(res_.energy_drift, 3) + " of max |E|");
}

void FrameWriter::render() {
  const auto t_r = Clock::now();
  double smax = 0;
  for (const auto& s : scene_.scalar) smax = std::max(smax, s.maxCoeff());
  scene_.scalar_max = smax > 0 ? smax : 1.0;
  scene_.width = spec_.width;
  scene_.height = spec_.height;
  scene_.camera_direction = spec_.camera_direction;
  scene_.view_up = spec_.view_up;
  scene_.title = spec_.name;
  std::vector<std::string> pngs;
  for (int i = 0; i < frame_; ++i)
    pngs.push_back((out_ / frame_name("frames/frame", i, ".png")).string());
  std::vector<int> sheet;
  const int ns = std::min(spec_.sheet_frames, frame_);
  for (int k = 0; k < ns; ++k)
    sheet.push_back(ns == 1 ? frame_ - 1
                            : static_cast<int>(std::lround(k * (frame_ - 1.0) / (ns - 1))));
  render_frames(scene_, pngs, (out_ / (spec_.name + "_contact_sheet.png")).string(), sheet,
                spec_.sheet_columns);
  res_.render_seconds = seconds_since(t_r);
  prog_.note("rendered " + std::to_string(frame_) + " frames and the contact sheet in " +
             fmt(res_.render_seconds, 3) + " s");
}

void write_record(const SimulateSpec& spec, const Body& body, const mss::DynamicsResult& dr,
                  const mesh::SkinBinding& skin, const SimulateResult& res,
                  const std::filesystem::path& out) {
  const Eigen::Vector3d &drag = spec.drag, &g = spec.gravity;
  const models::ModelEntry& entry = registry::model_registry().at(spec.model);
  nlohmann::json j = run_record("simulate");
  j["inputs"] = {{"name", spec.name},
                 {"surface", body.source},
                 {"scale", spec.scale},
                 {"brick_size", spec.brick_size},
                 {"model", spec.model},
                 {"model_options", spec.settings.json(entry.options)},
                 {"E", spec.material.E},
                 {"nu", spec.material.nu},
                 {"rho", spec.material.rho},
                 {"drive", kDrives.name(spec.drive)},
                 {"drag", {drag.x(), drag.y(), drag.z()}},
                 {"path", kLoadPaths.name(spec.path)},
                 {"path_time", spec.path_time},
                 {"integrator", mss::kIntegrators.name(spec.integrator)},
                 {"end_time", spec.end_time},
                 {"dt", res.dt},
                 {"alpha", spec.alpha},
                 {"beta", spec.beta},
                 {"newton_rtol", spec.newton_rtol},
                 {"gravity", {g.x(), g.y(), g.z()}},
                 {"fixed_boxes", describe_boxes(spec.fixed, spec.relative_boxes)},
                 {"dragged_boxes", describe_boxes(spec.dragged, spec.relative_boxes)}};
  const mesh::SurfaceReport& sr = res.surface_report;
  j["surface"] = {{"vertices", body.surface.vertices.rows()},
                  {"triangles", body.surface.triangles.rows()},
                  {"components", sr.components},
                  {"boundary_edges", sr.boundary_edges},
                  {"nonmanifold_edges", sr.nonmanifold_edges},
                  {"enclosed_volume", sr.enclosed_volume}};
  const mesh::VoxelizeStats& v = res.voxelize;
  j["voxelize"] = {{"cells", v.cells},
                   {"near_half_cells", v.near_half_cells},
                   {"brute_force_cells", v.brute_force_cells},
                   {"exact_evaluations", v.exact_evaluations},
                   {"far_evaluations", v.far_evaluations},
                   {"tree_nodes", v.tree_nodes},
                   {"threads", v.threads},
                   {"seconds", v.seconds}};
  const auto& n = body.grid.n;
  j["mesh"] = {{"bricks", res.bricks},
               {"nodes", res.nodes},
               {"grid", {n[0], n[1], n[2]}},
               {"brick_volume", res.bricks * std::pow(spec.brick_size, 3)},
               {"fixed_nodes", res.fixed_nodes},
               {"dragged_nodes", res.dragged_nodes},
               {"skin_extrapolated_vertices", skin.extrapolated},
               {"skin_rest_error", res.rest_skin_error}};
  j["run"] = {{"steps", dr.steps},
              {"dt", res.dt},
              {"stable_explicit_dt", res.stable_dt},
              {"newton_iterations", dr.newton_iterations},
              {"factorizations", dr.factorizations},
              {"linear_solver", dr.linear_solver},
              {"explicit_steps", dr.lattice_stepper ? "lattice structure of arrays" : "flat"},
              {"frames", res.frames},
              {"energy_balance_error", res.energy_drift},
              {"max_displacement", res.max_displacement},
              {"drive_work", dr.drive_work},
              {"dissipated", dr.dissipated},
              {"seconds",
               {{"voxelize", res.voxelize_seconds},
                {"dynamics", res.simulate_seconds},
                {"render", res.render_seconds},
                {"total", res.total_seconds}}},
              {"steps_per_second", res.steps_per_second}};
  write_json((out / (spec.name + ".json")).string(), j);
}

}  // namespace mssfem::experiments::simulate_run
