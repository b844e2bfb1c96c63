// The parameter-file sections of parameter_sections.hpp: every key's name, default, pattern and
// documentation, and its reading into typed members. The one translation unit of experiments/
// that includes deal.II (its ParameterHandler only).
#include "input/parameter_sections.hpp"

#include <deal.II/base/parameter_handler.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>
#include <vector>

#include "input/parameter_text.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments::parameters {
namespace {

using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;
using detail::numbers;
using detail::split;
using detail::vec3;

// ParameterHandler's get_double / get_integer, with a value the pattern accepted but that is not
// a normal number of its type (a denormal such as 1e-310, an integer beyond long) refused by
// name instead of escaping as a deal.II exception.
double get_double(ParameterHandler& prm, const char* section, const std::string& key) {
  const std::string text = prm.get(key);
  double v = 0;
  try {
    v = prm.get_double(key);
  } catch (const std::exception&) {
    v = std::numeric_limits<double>::quiet_NaN();
  }
  if (!std::isfinite(v) || (v != 0 && std::abs(v) < std::numeric_limits<double>::min()))
    throw InputError(std::string("parameter '") + section + "/" + key + "' = '" + text +
                     "': not a normal double (0, or 2.2e-308 <= |x| <= 1.8e308)");
  return v;
}
long get_integer(ParameterHandler& prm, const char* section, const std::string& key) {
  try {
    return prm.get_integer(key);
  } catch (const std::exception&) {
    throw InputError(std::string("parameter '") + section + "/" + key + "' = '" + prm.get(key) +
                     "': not an integer in the range of long");
  }
}

/// 'name: value; ...' (run: Boundary/Sets, Boundary/Prescribed displacement, Loads/Traction
/// resultant): the name is the first word before the colon.
NamedItems named_items(const std::string& text, const std::string& key) {
  NamedItems out;
  for (const auto& item : split(text, ';')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos || colon == 0)
      throw InputError("parameter '" + key + "': item '" + item + "' must be 'name: value'");
    const auto words = split(item.substr(0, colon), ' ');
    out.push_back({words.empty() ? "" : words[0], item.substr(colon + 1)});
  }
  return out;
}

/// 'x0, y0, z0 : x1, y1, z1; ...' (simulate: Boundary/Fixed boxes, Boundary/Dragged boxes).
std::vector<NodeBox> boxes(const std::string& text, const std::string& key) {
  std::vector<NodeBox> out;
  for (const auto& item : split(text, ';')) {
    const auto parts = split(item, ':');
    if (parts.size() != 2)
      throw InputError("parameter '" + key + "': box '" + item +
                       "' must be 'x0, y0, z0 : x1, y1, z1'");
    NodeBox b{vec3(parts[0], key), vec3(parts[1], key)};
    if (!(b.lo.array() <= b.hi.array()).all())
      throw InputError("parameter '" + key + "': box '" + item +
                       "' has a lower corner above its upper corner");
    out.push_back(b);
  }
  return out;
}

}  // namespace

ParameterFile::ParameterFile() : prm_(std::make_unique<ParameterHandler>()) {}
ParameterFile::~ParameterFile() = default;

namespace {
// deal.II's ParameterHandler reads `include FILE` lines (FILE relative to the working directory)
// by recursion without a limit: a file that includes itself overflows the stack. Walks the
// includes first and refuses a cycle or a depth above 16, naming the chain. Returns whether
// `path` itself has a `set` or `include` line.
bool check_includes(const std::string& path, std::vector<std::string>& chain) {
  namespace fs = std::filesystem;
  const std::string id = fs::weakly_canonical(fs::path(path)).string();
  auto show = [&] {
    std::string c;
    for (const auto& f : chain) c += f + " -> ";
    return c + path;
  };
  if (std::find(chain.begin(), chain.end(), id) != chain.end())
    throw InputError("include cycle: " + show());
  if (chain.size() >= 16) throw InputError("includes nested deeper than 16: " + show());
  chain.push_back(id);
  std::ifstream in(path);
  std::string line;
  bool content = false;
  while (std::getline(in, line)) {
    line = line.substr(0, line.find('#'));
    std::replace(line.begin(), line.end(), '\t', ' ');
    const auto b = line.find_first_not_of(' '), e = line.find_last_not_of(" \r");
    if (b == std::string::npos) continue;
    line = line.substr(b, e - b + 1);
    content = content || line.rfind("set ", 0) == 0 || line.rfind("SET ", 0) == 0;
    if (line.rfind("include ", 0) != 0 && line.rfind("INCLUDE ", 0) != 0) continue;
    content = true;
    const std::string file = line.substr(line.find_first_not_of(' ', 8));
    if (!fs::is_regular_file(file))
      throw InputError("'" + path + "' includes '" + file + "': no such file");
    check_includes(file, chain);
  }
  chain.pop_back();
  return content;
}
}  // namespace

void ParameterFile::parse(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw InputError(std::filesystem::exists(path) ? "not a regular file" : "no such file");
  std::vector<std::string> chain;
  // A file that sets and includes nothing (empty, blank or comments only) is not the one meant.
  if (!check_includes(path, chain))
    throw InputError(
        "sets no parameter (empty, or comments only); `--print-parameters` prints "
        "every parameter with its default");
  prm_->parse_input(path, "", /*skip_undefined=*/false);  // unknown keys are errors
}

void ParameterFile::print_prm(std::ostream& out) const {
  prm_->print_parameters(out, ParameterHandler::OutputStyle::PRM);
}

std::string ParameterFile::short_json() const {
  std::ostringstream out;
  prm_->print_parameters(out, ParameterHandler::OutputStyle::ShortJSON);
  return out.str();
}

std::string to_string(GeometryType t) {
  return kGeometryTypes.name(t);
}

// ---- Shared ----------------------------------------------------------------------------------

void Material::declare_parameters(ParameterHandler& prm, const Defaults& defaults) {
  prm.enter_subsection("Material");
  prm.declare_entry("Young's modulus", defaults.youngs_modulus, Double(0.0), "E in Pa, > 0");
  prm.declare_entry("Poisson's ratio", "0.3", Double(-1.0, 0.5), "nu, -1 < nu < 0.5");
  prm.declare_entry("Density", defaults.density, Double(0.0), defaults.density_doc);
  prm.leave_subsection();
}

void Material::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Material");
  youngs_modulus = get_double(prm, "Material", "Young's modulus");
  poissons_ratio = get_double(prm, "Material", "Poisson's ratio");
  density = get_double(prm, "Material", "Density");
  prm.leave_subsection();
}

namespace {

std::unique_ptr<dealii::Patterns::PatternBase> pattern(const models::ModelOption& o) {
  switch (o.kind) {
    case models::ModelOption::Kind::choice: {
      std::string keywords;
      for (const auto& k : o.keywords) keywords += (keywords.empty() ? "" : "|") + k.name;
      return std::make_unique<Selection>(keywords);
    }
    case models::ModelOption::Kind::integer:
      return std::make_unique<Integer>(static_cast<int>(o.min), static_cast<int>(o.max));
    case models::ModelOption::Kind::real:
      break;
  }
  return std::make_unique<Double>(o.min, o.max);
}

std::string documentation(const models::ModelOption& o) {
  std::string doc = o.help;
  for (const auto& k : o.keywords)
    doc += (k.name == o.keywords.front().name ? ": " : "; ") + k.name + " " + k.help;
  return doc;
}

}  // namespace

void ModelOptions::declare_parameters(ParameterHandler& prm, const std::string& subsection) {
  prm.enter_subsection(subsection);
  for (const models::ModelOption& o : registry::model_registry().options())
    prm.declare_entry(o.prm_key, o.text(o.default_value), *pattern(o), documentation(o));
  prm.leave_subsection();
}

void ModelOptions::parse_parameters(ParameterHandler& prm, const std::string& subsection) {
  prm.enter_subsection(subsection);
  for (const models::ModelOption& o : registry::model_registry().options())
    settings.set(o,
                 o.parse(prm.get(o.prm_key), "parameter '" + subsection + "/" + o.prm_key + "'"));
  prm.leave_subsection();
}

// ---- mssfem run -----------------------------------------------------------------------------

void Study::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Study");
  prm.declare_entry("Name", "my-study", Anything(), "Output stem: <Name>.csv, <Name>.json, ...");
  std::string names;
  for (const auto& n : registry::model_registry().names()) names += (names.empty() ? "" : ", ") + n;
  prm.declare_entry("Models", "", Anything(),
                    "Comma-separated registered models (`mssfem models`); empty: all of " + names);
  prm.declare_entry("Resolutions", "2x2x6, 4x4x12", Anything(),
                    "Comma-separated bricks per axis NXxNYxNZ, coarsest first (box, l-shape)");
  prm.declare_entry("Brick sizes", "", Anything(),
                    "Comma-separated brick edge lengths in m, coarsest first (surface geometry)");
  prm.declare_entry("Large load variant", "false", Bool(),
                    "Also solve with loads scaled to max |u| = 20 % of the largest extent");
  prm.leave_subsection();
  ModelOptions::declare_parameters(prm, "Study");
}

void Study::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Study");
  name = detail::file_name(prm.get("Name"), "parameter 'Study/Name'");
  const std::string model_text = prm.get("Models");
  models = split(model_text, ',');
  // Blank means every model; a list must not have empty items ("baudet,", ",").
  if (model_text.find_first_not_of(" \t") != std::string::npos &&
      models.size() !=
          static_cast<size_t>(std::count(model_text.begin(), model_text.end(), ',')) + 1)
    throw InputError("parameter 'Study/Models' = '" + model_text +
                     "': an empty item in the list (leave it blank for every model)");
  registry::check_models(models, "parameter 'Study/Models':");
  resolutions = split(prm.get("Resolutions"), ',');
  brick_sizes = split(prm.get("Brick sizes"), ',');
  large_load = prm.get_bool("Large load variant");
  prm.leave_subsection();
  model_options.parse_parameters(prm, "Study");
}

void StudyGeometry::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Geometry");
  prm.declare_entry("Type", "box", Selection(kGeometryTypes.pattern()), kGeometryTypes.help());
  prm.declare_entry("Lower corner", "0, 0, 0", Anything(), "x, y, z in m");
  prm.declare_entry("Upper corner", "0.1, 0.1, 0.3", Anything(), "x, y, z in m");
  prm.declare_entry("Notch x", "2", Double(), "l-shape: x where the notch starts, m");
  prm.declare_entry("Notch y", "2", Double(), "l-shape: y where the notch starts, m");
  prm.declare_entry("Mask file", "", FileName(),
                    "voxel-mask: text file (mesh/geometry.hpp format)");
  prm.declare_entry("Surface file", "", FileName(), "surface: OFF, STL, OBJ or PLY, m");
  prm.declare_entry("Mesh files", "", Anything(),
                    "mesh-file: comma-separated .vtu, .vtk or .msh files of linear hexahedra (m), "
                    "coarsest first: the study's resolutions, labelled by file stem; their "
                    "tagged boundary quads are the sets (docs/meshes.md)");
  prm.declare_entry("Block corners",
                    "0, 0, 0; 1, 0, 0; 0, 1, 0; 1, 1, 0; 0, 0, 1; 1, 0, 1; 0, 1, 1; 1, 1, 1",
                    Anything(),
                    "mapped-block: 8 points 'x, y, z; ...' in m, corner a = sx + 2 sy + 4 sz "
                    "(s the unit-cube corner); its faces are the sets s1=0, s1=1, ..., s3=1");
  prm.leave_subsection();
}

void StudyGeometry::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Geometry");
  type = kGeometryTypes.parse(prm.get("Type"));
  lower_text = prm.get("Lower corner");
  upper_text = prm.get("Upper corner");
  lower = vec3(lower_text, "Geometry/Lower corner");
  upper = vec3(upper_text, "Geometry/Upper corner");
  notch_x = get_double(prm, "Geometry", "Notch x");
  notch_y = get_double(prm, "Geometry", "Notch y");
  mask_file = prm.get("Mask file");
  surface_file = prm.get("Surface file");
  mesh_files = split(prm.get("Mesh files"), ',');
  const std::vector<std::string> points = split(prm.get("Block corners"), ';');
  if (points.size() != 8)
    throw InputError("parameter 'Geometry/Block corners' has " + std::to_string(points.size()) +
                     " points (must be 8, 'x, y, z; ...')");
  for (int a = 0; a < 8; ++a)
    block_corners.row(a) =
        vec3(points[static_cast<size_t>(a)], "Geometry/Block corners").transpose();
  prm.leave_subsection();
}

void StudyBoundary::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Boundary");
  prm.declare_entry("Sets", "base: z=0; top: z=0.3", Anything(),
                    "Named boundary face sets, 'name: axis=value; ...' with axis x, y or z "
                    "(the boundary faces on that plane), or 'name: s1=0' ... 's3=1' (a face of "
                    "a mapped block); a mesh-file geometry adds the files' sets");
  prm.declare_entry("Clamped", "base", Anything(), "Comma-separated sets with u = 0");
  prm.declare_entry("Prescribed displacement", "", Anything(),
                    "'set: ux, uy, uz; ...' (m) prescribed on all three components");
  prm.leave_subsection();
}

void StudyBoundary::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Boundary");
  sets = named_items(prm.get("Sets"), "Boundary/Sets");
  clamped = split(prm.get("Clamped"), ',');
  prescribed = named_items(prm.get("Prescribed displacement"), "Boundary/Prescribed displacement");
  prm.leave_subsection();
}

void Loads::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Loads");
  prm.declare_entry("Traction resultant", "top: 2e-6, 0, 0", Anything(),
                    "'set: Fx, Fy, Fz; ...' uniform traction whose resultant is F (N)");
  prm.declare_entry("Gravity", "0, 0, 0", Anything(), "gx, gy, gz in m/s^2 (needs Density > 0)");
  prm.leave_subsection();
}

void Loads::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Loads");
  tractions = named_items(prm.get("Traction resultant"), "Loads/Traction resultant");
  gravity = vec3(prm.get("Gravity"), "Loads/Gravity");
  prm.leave_subsection();
}

void Reference::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Reference");
  prm.declare_entry("Tolerance", "0.001", Double(1e-8, 0.5),
                    "Converged when sampled u changes by less than this fraction of max |u|");
  prm.declare_entry("Max DOFs", "1500000", Integer(1000), "Largest reference step attempted");
  prm.leave_subsection();
}

void Reference::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Reference");
  tolerance = get_double(prm, "Reference", "Tolerance");
  max_dofs = get_integer(prm, "Reference", "Max DOFs");
  prm.leave_subsection();
}

// ---- mssfem simulate ------------------------------------------------------------------------

void Simulation::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Simulation");
  prm.declare_entry("Name", "simulation", Anything(), "Output folder and stem: <out>/<Name>/");
  std::string models;
  for (const std::string& m : simulate_models()) models += (models.empty() ? "" : "|") + m;
  prm.declare_entry("Model", "baudet", Selection(models),
                    "The registered model set in motion (`mssfem models`; its options are keys "
                    "of the Material section)");
  prm.leave_subsection();
}

void Simulation::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Simulation");
  name = detail::file_name(prm.get("Name"), "parameter 'Simulation/Name'");
  model = prm.get("Model");
  prm.leave_subsection();
}

void SimulateGeometry::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Geometry");
  prm.declare_entry("Surface file", "", Anything(),
                    "Triangle surface (OFF, STL, OBJ, PLY). $VAR and ${VAR} expand from the "
                    "environment (MSSFEM_DATA defaults to $HOME/.cache/mssfem, where scripts/setup "
                    "unpacks CGAL's sample meshes); relative paths are relative to this file");
  prm.declare_entry("Scale", "1", Double(0.0), "Surface units -> metres (> 0)");
  prm.declare_entry("Brick size", "0.05", Double(0.0), "Brick edge length, m (after Scale)");
  prm.leave_subsection();
}

void SimulateGeometry::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Geometry");
  surface_file = expand_path(prm.get("Surface file"));
  scale = get_double(prm, "Geometry", "Scale");
  brick_size = get_double(prm, "Geometry", "Brick size");
  prm.leave_subsection();
}

void SimulateBoundary::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Boundary");
  prm.declare_entry("Box coordinates", "relative", Selection(kBoxCoordinates.pattern()),
                    kBoxCoordinates.help());
  prm.declare_entry("Fixed boxes", "0, 0, 0 : 1, 0.05, 1", Anything(),
                    "'x0, y0, z0 : x1, y1, z1; ...': brick nodes inside any box are held at rest "
                    "(empty: none)");
  prm.declare_entry("Dragged boxes", "0, 0.9, 0 : 1, 1, 1", Anything(),
                    "'x0, y0, z0 : x1, y1, z1; ...': brick nodes inside any box are dragged");
  prm.declare_entry("Drive", "displacement", Selection(kDrives.pattern()), kDrives.help());
  prm.declare_entry("Drag", "0.1, 0, 0", Anything(), "Drag vector: m (displacement) or N (force)");
  prm.declare_entry("Path", "smooth-ramp", Selection(kLoadPaths.pattern()),
                    "p(t): " + kLoadPaths.help());
  prm.declare_entry("Path time", "1", Double(0.0), "T: ramp duration or sine period, s");
  prm.declare_entry("Gravity", "0, 0, 0", Anything(), "gx, gy, gz in m/s^2");
  prm.leave_subsection();
}

void SimulateBoundary::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Boundary");
  relative_boxes = kBoxCoordinates.parse(prm.get("Box coordinates")) == BoxCoordinates::relative;
  fixed = boxes(prm.get("Fixed boxes"), "Boundary/Fixed boxes");
  dragged = boxes(prm.get("Dragged boxes"), "Boundary/Dragged boxes");
  drive = kDrives.parse(prm.get("Drive"));
  drag = vec3(prm.get("Drag"), "Boundary/Drag");
  path = kLoadPaths.parse(prm.get("Path"));
  path_time = get_double(prm, "Boundary", "Path time");
  gravity = vec3(prm.get("Gravity"), "Boundary/Gravity");
  prm.leave_subsection();
}

void Time::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Time");
  prm.declare_entry("Integrator", "implicit_euler", Selection(mss::kIntegrators.pattern()),
                    mss::kIntegrators.help());
  prm.declare_entry("End time", "2", Double(0.0), "s");
  prm.declare_entry("Time step", "0.01", Double(0.0),
                    "s; 0 with an explicit integrator: 0.9 x the stable step");
  prm.declare_entry("Rayleigh alpha", "0", Double(0.0), "Mass-proportional damping, 1/s");
  prm.declare_entry("Rayleigh beta", "0", Double(0.0), "Stiffness-proportional damping, s");
  prm.declare_entry(
      "Newton tolerance", "1e-6", Double(1e-14, 1e-2),
      "Implicit schemes: |residual| <= tol (|inertia| + |internal| + |external forces|)");
  prm.leave_subsection();
}

void Time::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Time");
  integrator = mss::kIntegrators.parse(prm.get("Integrator"));
  end_time = get_double(prm, "Time", "End time");
  time_step = get_double(prm, "Time", "Time step");
  rayleigh_alpha = get_double(prm, "Time", "Rayleigh alpha");
  rayleigh_beta = get_double(prm, "Time", "Rayleigh beta");
  newton_tolerance = get_double(prm, "Time", "Newton tolerance");
  prm.leave_subsection();
}

void Output::declare_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Output");
  prm.declare_entry("Frames", "25", Integer(2, 10000),
                    "Series entries (first and last step included)");
  prm.declare_entry("Write series", "true", Bool(),
                    ".pvd series of the bricks (.vtu) and skin (.vtp)");
  prm.declare_entry("Render", "true", Bool(), "PNG frames and a contact sheet (VTK off-screen)");
  prm.declare_entry("Image size", "640, 480", Anything(), "width, height in pixels");
  prm.declare_entry("Contact sheet frames", "8", Integer(1, 100), "Frames on the contact sheet");
  prm.declare_entry("Contact sheet columns", "4", Integer(1, 100), "Tiles per row");
  prm.declare_entry("Camera direction", "1, 0.4, 1", Anything(),
                    "From the scene centre towards the camera");
  prm.declare_entry("View up", "0, 1, 0", Anything(), "Up direction of the pictures");
  prm.leave_subsection();
}

void Output::parse_parameters(ParameterHandler& prm) {
  prm.enter_subsection("Output");
  frames = static_cast<int>(get_integer(prm, "Output", "Frames"));
  write_series = prm.get_bool("Write series");
  render = prm.get_bool("Render");
  const Eigen::VectorXd size = numbers(prm.get("Image size"), "Output/Image size", 2);
  width = static_cast<int>(size(0));
  height = static_cast<int>(size(1));
  sheet_frames = static_cast<int>(get_integer(prm, "Output", "Contact sheet frames"));
  sheet_columns = static_cast<int>(get_integer(prm, "Output", "Contact sheet columns"));
  camera_direction = vec3(prm.get("Camera direction"), "Output/Camera direction");
  view_up = vec3(prm.get("View up"), "Output/View up");
  prm.leave_subsection();
}

}  // namespace mssfem::experiments::parameters
