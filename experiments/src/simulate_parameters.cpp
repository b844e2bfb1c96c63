// Parameter file of `mssfem simulate` (deal.II ParameterHandler: typed keys with ranges and
// documentation; unknown keys are errors; `mssfem simulate --print-parameters` prints them).
#include <deal.II/base/parameter_handler.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "mssfem/experiments/simulate.hpp"
#include "mssfem/mesh/error.hpp"
#include "parameter_text.hpp"

namespace mssfem::experiments {
namespace {

using dealii::ParameterHandler;
using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare(ParameterHandler& prm) {
  prm.enter_subsection("Simulation");
  prm.declare_entry("Name", "simulation", Anything(), "Output folder and stem: <out>/<Name>/");
  prm.leave_subsection();
  prm.enter_subsection("Geometry");
  prm.declare_entry("Surface file", "", Anything(),
                    "Triangle surface (OFF, STL, OBJ, PLY). $VAR and ${VAR} expand from the "
                    "environment (MSSFEM_DATA defaults to $HOME/.cache/mssfem, where scripts/setup "
                    "unpacks CGAL's sample meshes); relative paths are relative to this file");
  prm.declare_entry("Scale", "1", Double(0.0), "Surface units -> metres (> 0)");
  prm.declare_entry("Brick size", "0.05", Double(0.0), "Brick edge length, m (after Scale)");
  prm.leave_subsection();
  prm.enter_subsection("Material");
  prm.declare_entry("Young's modulus", "1e5", Double(0.0), "E in Pa, > 0");
  prm.declare_entry("Poisson's ratio", "0.3", Double(-1.0, 0.5), "nu, -1 < nu < 0.5");
  prm.declare_entry("Density", "1000", Double(0.0), "rho in kg/m^3, > 0");
  prm.declare_entry("Corrective rule", "deformation", Selection("deformation|trace|applied|none"),
                    "Baudet corrective-force rule (model.md section 4)");
  prm.leave_subsection();
  prm.enter_subsection("Boundary");
  prm.declare_entry("Box coordinates", "relative", Selection("relative|absolute"),
                    "relative: box corners in fractions of the surface's bounding box (0 = min, "
                    "1 = max per axis); absolute: metres");
  prm.declare_entry("Fixed boxes", "0, 0, 0 : 1, 0.05, 1", Anything(),
                    "'x0, y0, z0 : x1, y1, z1; ...': brick nodes inside any box are held at rest "
                    "(empty: none)");
  prm.declare_entry("Dragged boxes", "0, 0.9, 0 : 1, 1, 1", Anything(),
                    "'x0, y0, z0 : x1, y1, z1; ...': brick nodes inside any box are dragged");
  prm.declare_entry("Drive", "displacement", Selection("displacement|force"),
                    "displacement: the dragged nodes move by Drag x p(t); force: Drag x p(t) is a "
                    "total force shared equally by the dragged nodes");
  prm.declare_entry("Drag", "0.1, 0, 0", Anything(), "Drag vector: m (displacement) or N (force)");
  prm.declare_entry("Path", "smooth-ramp", Selection("linear-ramp|smooth-ramp|sine|none"),
                    "p(t): linear-ramp min(t/T, 1); smooth-ramp 3s^2 - 2s^3, s = min(t/T, 1); "
                    "sine sin(2 pi t / T); none 1");
  prm.declare_entry("Path time", "1", Double(0.0), "T: ramp duration or sine period, s");
  prm.declare_entry("Gravity", "0, 0, 0", Anything(), "gx, gy, gz in m/s^2");
  prm.leave_subsection();
  prm.enter_subsection("Time");
  prm.declare_entry("Integrator", "implicit_euler",
                    Selection("implicit_euler|explicit|velocity_verlet|symplectic_euler"),
                    "implicit_euler (Newton per step) or explicit (velocity Verlet)");
  prm.declare_entry("End time", "2", Double(0.0), "s");
  prm.declare_entry("Time step", "0.01", Double(0.0),
                    "s; 0 with an explicit integrator: 0.9 x the stable step");
  prm.declare_entry("Rayleigh alpha", "0", Double(0.0), "Mass-proportional damping, 1/s");
  prm.declare_entry("Rayleigh beta", "0", Double(0.0), "Stiffness-proportional damping, s");
  prm.declare_entry("Newton tolerance", "1e-6", Double(1e-14, 1e-2),
                    "Implicit Euler: |residual| <= tol (|inertia| + |internal| + |external forces|)");
  prm.leave_subsection();
  prm.enter_subsection("Output");
  prm.declare_entry("Frames", "25", Integer(2, 10000), "Series entries (first and last step included)");
  prm.declare_entry("Write series", "true", Bool(), ".pvd series of the bricks (.vtu) and skin (.vtp)");
  prm.declare_entry("Render", "true", Bool(), "PNG frames and a contact sheet (VTK off-screen)");
  prm.declare_entry("Image size", "640, 480", Anything(), "width, height in pixels");
  prm.declare_entry("Contact sheet frames", "8", Integer(1, 100), "Frames on the contact sheet");
  prm.declare_entry("Contact sheet columns", "4", Integer(1, 100), "Tiles per row");
  prm.declare_entry("Camera direction", "1, 0.4, 1", Anything(),
                    "From the scene centre towards the camera");
  prm.declare_entry("View up", "0, 1, 0", Anything(), "Up direction of the pictures");
  prm.leave_subsection();
}

using detail::numbers;
using detail::split;
using detail::vec3;

std::vector<NodeBox> boxes(const std::string& text, const std::string& key) {
  std::vector<NodeBox> out;
  for (const auto& item : split(text, ';')) {
    const auto parts = split(item, ':');
    if (parts.size() != 2)
      throw InputError("parameter '" + key + "': box '" + item + "' must be 'x0, y0, z0 : x1, y1, z1'");
    NodeBox b{vec3(parts[0], key), vec3(parts[1], key)};
    if (!(b.lo.array() <= b.hi.array()).all())
      throw InputError("parameter '" + key + "': box '" + item + "' has a lower corner above its upper corner");
    out.push_back(b);
  }
  return out;
}

}  // namespace

void print_simulate_parameters() {
  ParameterHandler prm;
  declare(prm);
  prm.print_parameters(std::cout, ParameterHandler::OutputStyle::PRM);
}

SimulateSpec read_simulate_parameters(const std::string& path) {
  if (!std::filesystem::is_regular_file(path))
    throw InputError("parameter file '" + path + "': no such file");
  ParameterHandler prm;
  declare(prm);
  try {
    prm.parse_input(path, "", /*skip_undefined=*/false);
  } catch (const std::exception& e) {
    std::string msg = e.what();
    const auto pos = msg.find("Additional information:");
    if (pos != std::string::npos) msg = msg.substr(pos + 23);
    const auto lines = split(msg, '\n');
    throw InputError("parameter file '" + path + "': " + (lines.empty() ? msg : lines.front()) +
                     (lines.size() > 1 ? " " + lines[1] : ""));
  }
  SimulateSpec s;
  prm.enter_subsection("Simulation");
  s.name = prm.get("Name");
  prm.leave_subsection();
  prm.enter_subsection("Geometry");
  std::string surf = expand_path(prm.get("Surface file"));
  if (surf.empty()) throw InputError("parameter file '" + path + "': 'Geometry/Surface file' is required");
  if (std::filesystem::path(surf).is_relative())
    surf = (std::filesystem::path(path).parent_path() / surf).lexically_normal().string();
  s.surface_file = surf;
  s.scale = prm.get_double("Scale");
  s.brick_size = prm.get_double("Brick size");
  prm.leave_subsection();
  prm.enter_subsection("Material");
  s.material = {prm.get_double("Young's modulus"), prm.get_double("Poisson's ratio"), prm.get_double("Density")};
  s.corrective = prm.get("Corrective rule");
  prm.leave_subsection();
  prm.enter_subsection("Boundary");
  s.relative_boxes = prm.get("Box coordinates") == "relative";
  s.fixed = boxes(prm.get("Fixed boxes"), "Boundary/Fixed boxes");
  s.dragged = boxes(prm.get("Dragged boxes"), "Boundary/Dragged boxes");
  s.drive = prm.get("Drive");
  s.drag = vec3(prm.get("Drag"), "Boundary/Drag");
  s.path = prm.get("Path");
  s.path_time = prm.get_double("Path time");
  s.gravity = vec3(prm.get("Gravity"), "Boundary/Gravity");
  prm.leave_subsection();
  prm.enter_subsection("Time");
  s.integrator = prm.get("Integrator");
  s.end_time = prm.get_double("End time");
  s.dt = prm.get_double("Time step");
  s.alpha = prm.get_double("Rayleigh alpha");
  s.beta = prm.get_double("Rayleigh beta");
  s.newton_rtol = prm.get_double("Newton tolerance");
  prm.leave_subsection();
  prm.enter_subsection("Output");
  s.frames = static_cast<int>(prm.get_integer("Frames"));
  s.write_series = prm.get_bool("Write series");
  s.render = prm.get_bool("Render");
  const Eigen::VectorXd size = numbers(prm.get("Image size"), "Output/Image size", 2);
  s.width = static_cast<int>(size(0));
  s.height = static_cast<int>(size(1));
  s.sheet_frames = static_cast<int>(prm.get_integer("Contact sheet frames"));
  s.sheet_columns = static_cast<int>(prm.get_integer("Contact sheet columns"));
  s.camera_direction = vec3(prm.get("Camera direction"), "Output/Camera direction");
  s.view_up = vec3(prm.get("View up"), "Output/View up");
  if (!(s.camera_direction.norm() > 0) || !(s.view_up.norm() > 0))
    throw InputError("parameter file '" + path + "': Camera direction and View up must be non-zero");
  prm.leave_subsection();
  return s;
}

}  // namespace mssfem::experiments
