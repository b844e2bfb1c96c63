// A user's own study from a deal.II parameter file (ParameterHandler: every key typed, with a
// range and documentation; `mssfem run --print-parameters` prints the annotated defaults).
// The only deal.II include outside fem_reference/, and only its parameter handler.
#include <deal.II/base/parameter_handler.h>

#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "mssfem/experiments/model_list.hpp"
#include "mssfem/experiments/studies.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/surface.hpp"
#include "parameter_text.hpp"

namespace mssfem::experiments {
namespace {

using dealii::ParameterHandler;
using dealii::Patterns::Anything;
using dealii::Patterns::Bool;
using dealii::Patterns::Double;
using dealii::Patterns::FileName;
using dealii::Patterns::Integer;
using dealii::Patterns::Selection;

void declare(ParameterHandler& prm) {
  prm.enter_subsection("Study");
  prm.declare_entry("Name", "my-study", Anything(), "Output stem: <Name>.csv, <Name>.json, ...");
  std::string names;
  for (const auto& n : model_registry().names()) names += (names.empty() ? "" : ", ") + n;
  prm.declare_entry("Models", "", Anything(),
                    "Comma-separated registered models (`mssfem models`); empty: all of " + names);
  prm.declare_entry("Corrective rule", "deformation", Selection("deformation|trace|applied|none"),
                    "Baudet corrective-force rule (model.md section 4)");
  prm.declare_entry("Resolutions", "2x2x6, 4x4x12", Anything(),
                    "Comma-separated bricks per axis NXxNYxNZ, coarsest first (box, l-shape)");
  prm.declare_entry("Brick sizes", "", Anything(),
                    "Comma-separated brick edge lengths in m, coarsest first (surface geometry)");
  prm.declare_entry("Large load variant", "false", Bool(),
                    "Also solve with loads scaled to max |u| = 20 % of the largest extent");
  prm.leave_subsection();
  prm.enter_subsection("Geometry");
  prm.declare_entry("Type", "box", Selection("box|l-shape|voxel-mask|surface"),
                    "box: [Lower, Upper]; l-shape: box minus [Notch x, Upper x] x [Notch y, Upper y]; "
                    "voxel-mask: Mask file; surface: Surface file voxelized at Brick sizes");
  prm.declare_entry("Lower corner", "0, 0, 0", Anything(), "x, y, z in m");
  prm.declare_entry("Upper corner", "0.1, 0.1, 0.3", Anything(), "x, y, z in m");
  prm.declare_entry("Notch x", "2", Double(), "l-shape: x where the notch starts, m");
  prm.declare_entry("Notch y", "2", Double(), "l-shape: y where the notch starts, m");
  prm.declare_entry("Mask file", "", FileName(), "voxel-mask: text file (mesh/geometry.hpp format)");
  prm.declare_entry("Surface file", "", FileName(), "surface: OFF, STL, OBJ or PLY, m");
  prm.leave_subsection();
  prm.enter_subsection("Material");
  prm.declare_entry("Young's modulus", "1", Double(0.0), "E in Pa, > 0");
  prm.declare_entry("Poisson's ratio", "0.3", Double(-1.0, 0.5), "nu, -1 < nu < 0.5");
  prm.declare_entry("Density", "0", Double(0.0), "rho in kg/m^3, >= 0");
  prm.leave_subsection();
  prm.enter_subsection("Boundary");
  prm.declare_entry("Sets", "base: z=0; top: z=0.3", Anything(),
                    "Named boundary face sets, 'name: axis=value; ...' with axis x, y or z "
                    "(the boundary faces on that plane)");
  prm.declare_entry("Clamped", "base", Anything(), "Comma-separated sets with u = 0");
  prm.declare_entry("Prescribed displacement", "", Anything(),
                    "'set: ux, uy, uz; ...' (m) prescribed on all three components");
  prm.leave_subsection();
  prm.enter_subsection("Loads");
  prm.declare_entry("Traction resultant", "top: 2e-6, 0, 0", Anything(),
                    "'set: Fx, Fy, Fz; ...' uniform traction whose resultant is F (N)");
  prm.declare_entry("Gravity", "0, 0, 0", Anything(), "gx, gy, gz in m/s^2 (needs Density > 0)");
  prm.leave_subsection();
  prm.enter_subsection("Reference");
  prm.declare_entry("Tolerance", "0.001", Double(1e-8, 0.5),
                    "Converged when sampled u changes by less than this fraction of max |u|");
  prm.declare_entry("Max DOFs", "1500000", Integer(1000), "Largest reference step attempted");
  prm.leave_subsection();
}

using detail::split;
using detail::vec3;

std::vector<std::pair<std::string, std::string>> named_items(const std::string& text, const std::string& key) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& item : split(text, ';')) {
    const auto colon = item.find(':');
    if (colon == std::string::npos || colon == 0)
      throw InputError("parameter '" + key + "': item '" + item + "' must be 'name: value'");
    out.push_back({split(item.substr(0, colon), ' ').empty() ? "" : split(item.substr(0, colon), ' ')[0],
                   item.substr(colon + 1)});
  }
  return out;
}

}  // namespace

void print_default_parameters() {
  ParameterHandler prm;
  declare(prm);
  prm.print_parameters(std::cout, ParameterHandler::OutputStyle::PRM);
}

void run_parameter_file(const std::string& path, const CommonOptions& o) {
  ParameterHandler prm;
  declare(prm);
  try {
    prm.parse_input(path, "", /*skip_undefined=*/false);  // unknown keys are errors
  } catch (const std::exception& e) {
    std::string msg = e.what();
    // deal.II's messages carry a long stack header; keep the explanatory part, all of it (the
    // entry's name, its value and the allowed pattern are on separate lines).
    const auto pos = msg.find("Additional information:");
    if (pos != std::string::npos) msg = msg.substr(pos + 23);
    for (const char* end : {"Stacktrace:", "--------"})
      if (msg.find(end) != std::string::npos) msg = msg.substr(0, msg.find(end));
    std::string joined;
    for (const auto& line : split(msg, '\n')) joined += (joined.empty() ? "" : " ") + line;
    throw InputError("parameter file '" + path + "': " + joined);
  }
  StructuralSpec s;
  prm.enter_subsection("Study");
  s.name = prm.get("Name");
  if (s.name.empty() || s.name.find('/') != std::string::npos)
    throw InputError("parameter 'Study/Name' = '" + s.name + "': must be a non-empty file stem");
  s.models = split(prm.get("Models"), ',');
  check_models(s.models, "parameter 'Study/Models':");
  s.corrective = prm.get("Corrective rule");
  const auto grid_res = split(prm.get("Resolutions"), ',');
  const auto brick_sizes = split(prm.get("Brick sizes"), ',');
  const bool large = prm.get_bool("Large load variant");
  prm.leave_subsection();
  prm.enter_subsection("Geometry");
  const std::string type = prm.get("Type");
  const std::string lo_text = prm.get("Lower corner"), hi_text = prm.get("Upper corner");
  const Eigen::Vector3d lo = vec3(lo_text, "Geometry/Lower corner");
  const Eigen::Vector3d hi = vec3(hi_text, "Geometry/Upper corner");
  const double xn = prm.get_double("Notch x"), yn = prm.get_double("Notch y");
  const std::string mask_file = prm.get("Mask file"), surface_file = prm.get("Surface file");
  prm.leave_subsection();
  prm.enter_subsection("Material");
  const mesh::Material mat{prm.get_double("Young's modulus"), prm.get_double("Poisson's ratio"),
                           prm.get_double("Density")};
  prm.leave_subsection();
  mesh::validate(mat);
  s.E = mat.E;
  s.nu = mat.nu;
  prm.enter_subsection("Boundary");
  const auto sets = named_items(prm.get("Sets"), "Boundary/Sets");
  const auto clamped = split(prm.get("Clamped"), ',');
  const auto prescribed = named_items(prm.get("Prescribed displacement"), "Boundary/Prescribed displacement");
  prm.leave_subsection();
  prm.enter_subsection("Loads");
  const auto tractions = named_items(prm.get("Traction resultant"), "Loads/Traction resultant");
  const Eigen::Vector3d gravity = vec3(prm.get("Gravity"), "Loads/Gravity");
  prm.leave_subsection();
  CommonOptions opts = o;
  prm.enter_subsection("Reference");
  opts.reference_tolerance = prm.get_double("Tolerance");
  opts.reference_max_dofs = prm.get_integer("Max DOFs");
  prm.leave_subsection();
  opts.large_load = large;

  if (type == "box" || type == "l-shape")
    for (int d = 0; d < 3; ++d)
      if (!(hi[d] > lo[d]))
        throw InputError("parameters 'Geometry/Lower corner' = '" + lo_text +
                         "' and 'Geometry/Upper corner' = '" + hi_text +
                         "': the upper corner must exceed the lower one along " + "xyz"[d]);
  if (type == "voxel-mask") (void)mesh::read_voxel_mask(mask_file);  // refuse a bad mask now

  // Geometry per resolution label.
  std::shared_ptr<mesh::TriangleSurface> surface;
  if (type == "surface") {
    if (brick_sizes.empty()) throw InputError("parameter 'Study/Brick sizes' must list at least one size for a surface");
    for (const auto& b : brick_sizes) {
      double h = 0;
      size_t used = 0;
      try {
        h = std::stod(b, &used);
      } catch (...) {
        used = 0;
      }
      if (used != b.size() || !(h > 0) || !std::isfinite(h))
        throw InputError("parameter 'Study/Brick sizes': '" + b + "' is not a size > 0 (m)");
    }
    surface = std::make_shared<mesh::TriangleSurface>(mesh::read_surface(surface_file));
    for (const auto& b : brick_sizes) s.resolutions.push_back("h=" + b);
  } else if (type == "voxel-mask") {
    s.resolutions = {"mask"};
  } else {
    if (grid_res.empty()) throw InputError("parameter 'Study/Resolutions' must list at least one resolution");
    for (const auto& r : grid_res) mesh::parse_resolution(r);  // validate now
    s.resolutions = grid_res;
  }
  s.characteristic_length = (hi - lo).maxCoeff();
  s.build = [=](const std::string& label) {
    mesh::Problem p;
    if (type == "box") {
      p.mesh = mesh::build_hex_mesh(mesh::box_grid(lo, hi, mesh::parse_resolution(label)));
    } else if (type == "l-shape") {
      p.mesh = mesh::build_hex_mesh(mesh::l_shape_grid(lo, hi, xn, yn, mesh::parse_resolution(label)));
    } else if (type == "voxel-mask") {
      p.mesh = mesh::build_hex_mesh(mesh::read_voxel_mask(mask_file));
    } else {
      double h = 0;
      try {
        h = std::stod(label.substr(2));
      } catch (...) {
      }
      if (!(h > 0)) throw InputError("parameter 'Study/Brick sizes': '" + label.substr(2) + "' is not a size > 0");
      try {
        p.mesh = mesh::build_hex_mesh(mesh::voxelize(*surface, Eigen::Vector3d::Constant(h)));
      } catch (const InputError& e) {
        throw InputError("surface '" + surface_file + "' at brick size " + label.substr(2) + ": " + e.what());
      }
    }
    p.material = mat;
    for (const auto& [name, plane] : sets) {
      const auto eq = plane.find('=');
      const std::string axis = eq == std::string::npos ? "" : split(plane.substr(0, eq), ' ').front();
      if (eq == std::string::npos || (axis != "x" && axis != "y" && axis != "z"))
        throw InputError("parameter 'Boundary/Sets': set '" + name + "' plane '" + plane + "' must be 'x=value', 'y=value' or 'z=value'");
      double value = 0;
      try {
        value = std::stod(plane.substr(eq + 1));
      } catch (...) {
        throw InputError("parameter 'Boundary/Sets': set '" + name + "' value '" + plane.substr(eq + 1) + "' is not a number");
      }
      p.sets[name] = mesh::faces_on_plane(p.mesh, axis[0] - 'x', value);
    }
    for (const auto& c : clamped) p.dirichlet.push_back({c, {true, true, true}, Eigen::Vector3d::Zero()});
    for (const auto& [name, v] : prescribed)
      p.dirichlet.push_back({name, {true, true, true}, vec3(v, "Boundary/Prescribed displacement")});
    for (const auto& [name, v] : tractions)
      p.tractions.push_back({name, mesh::traction_for_resultant(p, name, vec3(v, "Loads/Traction resultant"))});
    if (gravity.norm() > 0) p.gravity = gravity;
    mesh::validate(p);
    return p;
  };
  const std::string file = path;
  s.describe = [file, type](nlohmann::json& j) {
    j["parameter_file"] = file;
    j["geometry_type"] = type;
  };
  // The fully resolved parameters go into the record.
  std::ostringstream resolved;
  prm.print_parameters(resolved, ParameterHandler::OutputStyle::ShortJSON);
  const std::string resolved_text = resolved.str();
  s.finish = [resolved_text](const std::string&, nlohmann::json& j) {
    j["parameters"] = nlohmann::json::parse(resolved_text, nullptr, false);
  };
  run_structural(s, opts);
}

}  // namespace mssfem::experiments
