// Parameter file of `mssfem simulate` (deal.II ParameterHandler: typed keys with ranges and
// documentation; unknown keys are errors; `mssfem simulate --print-parameters` prints them). The
// sections are the structs of parameter_sections.hpp (Simulation, SimulateGeometry, Material, ...).
#include <filesystem>
#include <iostream>

#include "input/parameter_sections.hpp"
#include "input/parameter_text.hpp"
#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {
namespace {

using detail::split;

/// Defaults of the simulate file's Material section.
constexpr parameters::Material::Defaults kMaterialDefaults{"1e5", "1000", "rho in kg/m^3, > 0"};

/// The sections of the simulate file, in the order they are read (and checked).
struct SimulateSections {
  parameters::Simulation simulation;
  parameters::SimulateGeometry geometry;
  parameters::Material material;
  parameters::ModelOptions model_options;  ///< keys "Material/Corrective rule", ...
  parameters::SimulateBoundary boundary;
  parameters::Time time;
  parameters::Output output;

  static void declare_parameters(parameters::ParameterHandler& prm);
};

void SimulateSections::declare_parameters(parameters::ParameterHandler& prm) {
  parameters::Simulation::declare_parameters(prm);
  parameters::SimulateGeometry::declare_parameters(prm);
  parameters::Material::declare_parameters(prm, kMaterialDefaults);
  parameters::ModelOptions::declare_parameters(prm, "Material");
  parameters::SimulateBoundary::declare_parameters(prm);
  parameters::Time::declare_parameters(prm);
  parameters::Output::declare_parameters(prm);
}

}  // namespace

void print_simulate_parameters() {
  parameters::ParameterFile file;
  SimulateSections::declare_parameters(file.prm());
  file.print_prm(std::cout);
}

SimulateSpec read_simulate_parameters(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw InputError("parameter file '" + path + "': no such file");
  parameters::ParameterFile file;
  SimulateSections::declare_parameters(file.prm());
  try {
    file.parse(path);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    const auto pos = msg.find("Additional information:");
    if (pos != std::string::npos) msg = msg.substr(pos + 23);
    const auto lines = split(msg, '\n');
    throw InputError("parameter file '" + path + "': " + (lines.empty() ? msg : lines.front()) +
                     (lines.size() > 1 ? " " + lines[1] : ""));
  }
  // Read section by section; each refuses its own bad values in this order.
  SimulateSections in;
  auto& prm = file.prm();
  in.simulation.parse_parameters(prm);
  in.geometry.parse_parameters(prm);
  std::string surf = in.geometry.surface_file;
  if (surf.empty())
    throw InputError("parameter file '" + path + "': 'Geometry/Surface file' is required");
  if (std::filesystem::path(surf).is_relative())
    surf = (std::filesystem::path(path).parent_path() / surf).lexically_normal().string();
  in.material.parse_parameters(prm);
  in.model_options.parse_parameters(prm, "Material");
  in.boundary.parse_parameters(prm);
  in.time.parse_parameters(prm);
  in.output.parse_parameters(prm);
  if (!(in.output.camera_direction.norm() > 0) || !(in.output.view_up.norm() > 0))
    throw InputError("parameter file '" + path +
                     "': Camera direction and View up must be non-zero");

  SimulateSpec s;
  s.name = in.simulation.name;
  s.surface_file = surf;
  s.scale = in.geometry.scale;
  s.brick_size = in.geometry.brick_size;
  s.material = in.material.material();
  s.model = in.simulation.model;
  s.settings = in.model_options.settings;
  s.relative_boxes = in.boundary.relative_boxes;
  s.fixed = in.boundary.fixed;
  s.dragged = in.boundary.dragged;
  s.drive = in.boundary.drive;
  s.drag = in.boundary.drag;
  s.path = in.boundary.path;
  s.path_time = in.boundary.path_time;
  s.gravity = in.boundary.gravity;
  s.integrator = in.time.integrator;
  s.end_time = in.time.end_time;
  s.dt = in.time.time_step;
  s.alpha = in.time.rayleigh_alpha;
  s.beta = in.time.rayleigh_beta;
  s.newton_rtol = in.time.newton_tolerance;
  s.frames = in.output.frames;
  s.write_series = in.output.write_series;
  s.render = in.output.render;
  s.width = in.output.width;
  s.height = in.output.height;
  s.sheet_frames = in.output.sheet_frames;
  s.sheet_columns = in.output.sheet_columns;
  s.camera_direction = in.output.camera_direction;
  s.view_up = in.output.view_up;
  return s;
}

}  // namespace mssfem::experiments
