// One struct per section of the `mssfem run` and `mssfem simulate` parameter files, after deal.II
// step-44's Parameters::* structs: declare_parameters() declares the section's keys (names,
// defaults, patterns and documentation), parse_parameters() reads them into typed members
// (Selections into enums). Sections the two files share (Material, the corrective rule) are one
// struct. Only parameter_sections.cpp includes deal.II: the drivers reach the ParameterHandler
// through ParameterFile.
#pragma once
#include <Eigen/Core>
#include <iosfwd>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/model_options.hpp"
#include "mssfem/mss/forces/corrective.hpp"

namespace dealii {
class ParameterHandler;
}

namespace mssfem::experiments::parameters {

using dealii::ParameterHandler;

/// A deal.II ParameterHandler (kept behind a pointer so the drivers need not include deal.II).
class ParameterFile {
 public:
  ParameterFile();
  ~ParameterFile();
  ParameterFile(const ParameterFile&) = delete;
  ParameterFile& operator=(const ParameterFile&) = delete;
  ParameterHandler& prm() { return *prm_; }
  /// parse_input with unknown keys as errors; deal.II's exception (a std::exception) propagates.
  void parse(const std::string& path);
  void print_prm(std::ostream& out) const;  ///< annotated keys (OutputStyle::PRM)
  std::string short_json() const;           ///< resolved values (OutputStyle::ShortJSON)

 private:
  std::unique_ptr<ParameterHandler> prm_;
};

// ---- Shared by run and simulate ----------------------------------------------------------------

/// Section "Material" (both files; linear elastic, mesh/problem.hpp). The defaults differ.
struct Material {
  struct Defaults {
    const char* youngs_modulus;  ///< default E text
    const char* density;         ///< default rho text
    const char* density_doc;     ///< documentation of "Density"
  };
  double youngs_modulus = 1;    ///< E, Pa
  double poissons_ratio = 0.3;  ///< nu, dimensionless
  double density = 0;           ///< rho, kg/m^3
  static void declare_parameters(ParameterHandler& prm, const Defaults& defaults);
  void parse_parameters(ParameterHandler& prm);
  mesh::Material material() const { return {youngs_modulus, poissons_ratio, density}; }
};

/// The models' own options (run: in Study; simulate: in Material), one key each, declared from
/// the registry's declarations (models/model_options.hpp: key, pattern from the choices or the
/// range, documentation, default): "Corrective rule", "Mss-mc base", ...
struct ModelOptions {
  models::ModelSettings settings;  ///< every option, as the file sets it or its default
  static void declare_parameters(ParameterHandler& prm, const std::string& subsection);
  void parse_parameters(ParameterHandler& prm, const std::string& subsection);
};

// ---- mssfem run (parameters.cpp) ---------------------------------------------------------------

/// Section "Study". parse_parameters refuses a bad Name and unregistered Models.
struct Study {
  std::string name;                      ///< output stem
  std::vector<std::string> models;       ///< registered model names; empty: all
  ModelOptions model_options;            ///< "Corrective rule", "Mss-mc base", ...
  std::vector<std::string> resolutions;  ///< NXxNYxNZ texts, coarsest first (box, l-shape)
  std::vector<std::string> brick_sizes;  ///< brick edge texts in m, coarsest first (surface)
  bool large_load = false;               ///< also the large-load variant
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Key "Geometry/Type" of the run file.
enum class GeometryType { box, l_shape, voxel_mask, surface, mapped_block, mesh_file };
inline constexpr Choice<GeometryType> kGeometryTypeChoices[] = {
    {GeometryType::box, "box", "[Lower, Upper]"},
    {GeometryType::l_shape, "l-shape", "box minus [Notch x, Upper x] x [Notch y, Upper y]"},
    {GeometryType::voxel_mask, "voxel-mask", "Mask file"},
    {GeometryType::surface, "surface", "Surface file voxelized at Brick sizes"},
    {GeometryType::mapped_block, "mapped-block",
     "the trilinear block of Block corners, subdivided at Resolutions (general bricks: models "
     "that take box bricks only are skipped)"},
    {GeometryType::mesh_file, "mesh-file",
     "the hexahedral meshes of Mesh files, with their boundary sets"}};
inline constexpr Choices<GeometryType> kGeometryTypes{"geometry type", kGeometryTypeChoices};
std::string to_string(GeometryType t);  ///< the Selection keyword ("l-shape", ...)

/// Section "Geometry" of the run file.
struct StudyGeometry {
  GeometryType type = GeometryType::box;
  std::string lower_text, upper_text;  ///< the corners as written (for error messages)
  Eigen::Vector3d lower = Eigen::Vector3d::Zero(), upper = Eigen::Vector3d::Zero();  ///< m
  double notch_x = 2, notch_y = 2;  ///< l-shape notch start, m
  /// mapped-block: 8 by 3 corner points (order a = sx + 2 sy + 4 sz), m
  Eigen::Matrix<double, 8, 3> block_corners = Eigen::Matrix<double, 8, 3>::Zero();
  std::string mask_file, surface_file;
  /// mesh-file: .vtu, .vtk or .msh paths (mesh/mesh_import.hpp), coarsest first
  std::vector<std::string> mesh_files;
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// 'name: value; ...' items of a parameter (InputError naming `key` for an item without a name).
using NamedItems = std::vector<std::pair<std::string, std::string>>;

/// Section "Boundary" of the run file.
struct StudyBoundary {
  NamedItems sets;                   ///< set name -> 'axis=value' plane text
  std::vector<std::string> clamped;  ///< sets with u = 0
  NamedItems prescribed;             ///< set name -> 'ux, uy, uz' text (m)
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Loads" of the run file.
struct Loads {
  NamedItems tractions;                               ///< set name -> 'Fx, Fy, Fz' text (N)
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s^2
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Reference" of the run file (the converged FEM reference).
struct Reference {
  double tolerance = 1e-3;  ///< fraction of max |u|
  long max_dofs = 1500000;  ///< largest reference step
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

// ---- mssfem simulate (simulate_parameters.cpp) ------------------------------------------------

/// Section "Simulation".
struct Simulation {
  std::string name;             ///< output folder and stem
  std::string model = "baudet";  ///< a model of simulate_models()
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Geometry" of the simulate file.
struct SimulateGeometry {
  std::string surface_file;  ///< after expand_path (the driver resolves it against the file)
  double scale = 1;          ///< surface units -> m
  double brick_size = 0.05;  ///< m
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Boundary" of the simulate file.
struct SimulateBoundary {
  bool relative_boxes = true;  ///< "Box coordinates": relative (true) or absolute (false)
  std::vector<NodeBox> fixed, dragged;
  Drive drive = Drive::displacement;
  Eigen::Vector3d drag = Eigen::Vector3d::Zero();  ///< m (displacement) or N (force)
  LoadPath path = LoadPath::smooth_ramp;
  double path_time = 1;                               ///< s
  Eigen::Vector3d gravity = Eigen::Vector3d::Zero();  ///< m/s^2
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Time".
struct Time {
  mss::Integrator integrator = mss::Integrator::implicit_euler;
  double end_time = 2;             ///< s
  double time_step = 0.01;         ///< s; 0 with an explicit integrator: 0.9 x the stable step
  double rayleigh_alpha = 0;       ///< mass-proportional damping, 1/s
  double rayleigh_beta = 0;        ///< stiffness-proportional damping, s
  double newton_tolerance = 1e-6;  ///< relative residual
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

/// Section "Output".
struct Output {
  int frames = 25;
  bool write_series = true, render = true;
  int width = 640, height = 480;  ///< pixels
  int sheet_frames = 8, sheet_columns = 4;
  Eigen::Vector3d camera_direction{1, 0.4, 1}, view_up{0, 1, 0};
  static void declare_parameters(ParameterHandler& prm);
  void parse_parameters(ParameterHandler& prm);
};

}  // namespace mssfem::experiments::parameters
