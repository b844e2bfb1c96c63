#pragma once
// `mssfem simulate FILE.prm` (paper section 6.4 / Fig. 13): a triangle surface ->
// bricks of a given size -> a registered model (Baudet's MSS by default) -> fixed and dragged
// node sets -> dynamics with Rayleigh damping -> .pvd series of the bricks and of the triangular
// skin they carry -> PNG frames and a contact sheet (VTK off-screen rendering; an Xvfb server is
// started when there is no display).
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mesh/surface.hpp"
#include "mssfem/models/model_options.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"

namespace mssfem::experiments {

/// An axis-aligned box selecting the brick nodes inside it (bounds included). Relative boxes are
/// in fractions of the surface's bounding box (0 = min, 1 = max per axis), absolute ones in m.
struct NodeBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Ones();
};

/// How the dragged nodes are driven (key "Boundary/Drive").
enum class Drive { displacement, force };
inline constexpr Choice<Drive> kDriveChoices[] = {
    {Drive::displacement, "displacement", "the dragged nodes move by Drag x p(t)"},
    {Drive::force, "force", "Drag x p(t) is a total force shared equally by the dragged nodes"}};
inline constexpr Choices<Drive> kDrives{"drive", kDriveChoices};

/// The drive's profile p(t), T the path time (key "Boundary/Path").
enum class LoadPath { linear_ramp, smooth_ramp, sine, none };
inline constexpr Choice<LoadPath> kLoadPathChoices[] = {
    {LoadPath::linear_ramp, "linear-ramp", "min(t/T, 1)"},
    {LoadPath::smooth_ramp, "smooth-ramp", "3s^2 - 2s^3, s = min(t/T, 1)"},
    {LoadPath::sine, "sine", "sin(2 pi t / T)"},
    {LoadPath::none, "none", "1"}};
inline constexpr Choices<LoadPath> kLoadPaths{"path", kLoadPathChoices};
/// p(t) of `path` with ramp duration or sine period T, s.
double path_profile(LoadPath path, double t, double T);

/// How the node boxes are given (key "Boundary/Box coordinates").
enum class BoxCoordinates { relative, absolute };
inline constexpr Choice<BoxCoordinates> kBoxCoordinateChoices[] = {
    {BoxCoordinates::relative, "relative",
     "box corners in fractions of the surface's bounding box (0 = min, 1 = max per axis)"},
    {BoxCoordinates::absolute, "absolute", "box corners in metres"}};
inline constexpr Choices<BoxCoordinates> kBoxCoordinates{"box coordinates", kBoxCoordinateChoices};

/// The registered models `simulate` can put in motion (those with a force model), in the
/// registry's order.
std::vector<std::string> simulate_models();

struct SimulateSpec {
  std::string name = "simulation";               ///< output stem and folder
  std::string surface_file;                      ///< OFF/STL/OBJ/PLY (unless `surface` set)
  std::optional<mesh::TriangleSurface> surface;  ///< in-memory surface (tests)
  double scale = 1.0;                            ///< surface units -> metres
  double brick_size = 0.05;                      ///< m (after scaling)
  mesh::Material material{1e5, 0.3, 1000};
  std::string model = "baudet";         ///< a name of simulate_models()
  models::ModelSettings settings;       ///< the model's options (unset: defaults)
  bool relative_boxes = true;           ///< BoxCoordinates::relative
  std::vector<NodeBox> fixed, dragged;  ///< unions of boxes
  Drive drive = Drive::displacement;
  Eigen::Vector3d drag = Eigen::Vector3d::Zero();  ///< m (displacement) or N (total force)
  LoadPath path = LoadPath::smooth_ramp;
  double path_time = 1.0;                             ///< ramp duration or sine period, s
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s^2
  mss::Integrator integrator = mss::Integrator::implicit_euler;
  double end_time = 2.0;           ///< s
  double dt = 0.01;                ///< s; 0: explicit stable step x safety
  double alpha = 0.0, beta = 0.0;  ///< Rayleigh damping
  double newton_rtol = 1e-6;       ///< implicit schemes: relative residual
  int frames = 25;                 ///< series entries (step 0 and the last included)
  bool render = true;
  int width = 640, height = 480;                ///< frame size, pixels
  int sheet_columns = 4, sheet_frames = 8;      ///< contact sheet layout
  Eigen::Vector3d camera_direction{1, 0.4, 1};  ///< from the focal point towards the camera
  Eigen::Vector3d view_up{0, 1, 0};
  bool write_series = true;  ///< .vtu/.vtp/.pvd files
};

struct SimulateResult {
  std::string out_dir;
  int bricks = 0, nodes = 0, fixed_nodes = 0, dragged_nodes = 0, steps = 0, frames = 0;
  int surface_vertices = 0, extrapolated_vertices = 0;
  mesh::SurfaceReport surface_report;
  double voxelize_seconds = 0, simulate_seconds = 0, render_seconds = 0, total_seconds = 0;
  mesh::VoxelizeStats voxelize;  ///< cells, near-1/2 cells, exact evaluations of the voxelizer
  double dt = 0, stable_dt = 0, steps_per_second = 0;
  double energy_drift = 0;  ///< max |E_total(t) - E_total(0) - drive_work + dissipated| / max(|E|)
  double max_displacement = 0;                ///< m, over the run
  double rest_skin_error = 0;                 ///< max |skin(rest) - surface vertices|, m
  std::vector<double> total_energy;           ///< per step
  std::vector<double> max_distance_change;    ///< per frame: max relative node-distance change
  std::vector<Eigen::MatrixX3d> node_frames;  ///< brick node positions per frame (tests)
};

/// Reads the parameter file (deal.II ParameterHandler; unknown keys are errors) into a spec.
/// `$VAR`/`${VAR}` in Surface file expand from the environment (MSSFEM_DATA defaults to
/// $HOME/.cache/mssfem), `~` to $HOME; relative paths are relative to the parameter file.
SimulateSpec read_simulate_parameters(const std::string& path);
void print_simulate_parameters();

/// Validates everything (surface, bricks, sets, model, time step, rendering) before writing
/// anything, then runs and writes into out_dir/<name>/. Throws InputError / SolverError.
SimulateResult run_simulation(const SimulateSpec& spec, const std::string& out_dir);

/// Expands environment variables and ~ in a path (see read_simulate_parameters).
std::string expand_path(const std::string& path);

// --- rendering (render.cpp) ---
struct RenderScene {
  const mesh::TriangleSurface* surface = nullptr;  ///< topology
  std::vector<Eigen::MatrixX3d> positions;         ///< per frame, #V by 3
  std::vector<Eigen::VectorXd> scalar;             ///< per frame, #V (|u|)
  std::vector<double> times;
  double scalar_max = 1;
  std::string scalar_name = "|u| (m)";
  std::vector<Eigen::MatrixX3d> marker_points[2];  ///< per frame: fixed, dragged node positions
  int width = 640, height = 480;
  Eigen::Vector3d camera_direction{1, 0.4, 1}, view_up{0, 1, 0};
  std::string title;
};
/// True when rendering can run (a DISPLAY, or Xvfb on the PATH); `why` says what is missing.
bool rendering_available(std::string* why);
/// Renders every frame to png_paths[i] and the frames `sheet` to a contact sheet (tiles at half
/// size, `columns` per row). Starts (and stops) an Xvfb server if there is no DISPLAY.
void render_frames(const RenderScene& scene, const std::vector<std::string>& png_paths,
                   const std::string& sheet_path, const std::vector<int>& sheet, int columns);

}  // namespace mssfem::experiments
