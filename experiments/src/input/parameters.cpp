// A user's own study from a deal.II parameter file (ParameterHandler: every key typed, with a
// range and documentation; `mssfem run --print-parameters` prints the annotated defaults). The
// sections are the structs of parameter_sections.hpp (Study, StudyGeometry, Material, ...).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "input/parameter_sections.hpp"
#include "input/parameter_text.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/mapped_block.hpp"
#include "mssfem/mesh/mesh_import.hpp"
#include "mssfem/mesh/surface.hpp"
#include "mssfem/registry/model_list.hpp"

namespace mssfem::experiments {
namespace {

using detail::split;
using detail::vec3;
using GeometryType = parameters::GeometryType;

/// Defaults of the run file's Material section.
constexpr parameters::Material::Defaults kMaterialDefaults{"1", "0", "rho in kg/m^3, >= 0"};

/// The sections of the run file, in the order they are read (and checked).
struct RunSections {
  parameters::Study study;
  parameters::StudyGeometry geometry;
  parameters::Material material;
  parameters::StudyBoundary boundary;
  parameters::Loads loads;
  parameters::Reference reference;

  static void declare_parameters(parameters::ParameterHandler& prm) {
    parameters::Study::declare_parameters(prm);
    parameters::StudyGeometry::declare_parameters(prm);
    parameters::Material::declare_parameters(prm, kMaterialDefaults);
    parameters::StudyBoundary::declare_parameters(prm);
    parameters::Loads::declare_parameters(prm);
    parameters::Reference::declare_parameters(prm);
  }
};

/// mesh-file: every file of 'Geometry/Mesh files' read (and checked) now, by resolution label
/// (the file's stem).
struct MeshFiles {
  std::map<std::string, mesh::ImportedMesh> meshes;
  std::map<std::string, std::string> paths;
  std::vector<std::string> labels;  ///< in the parameter's order
};

std::shared_ptr<const MeshFiles> read_mesh_files(const std::vector<std::string>& files) {
  if (files.empty())
    throw InputError(
        "parameter 'Geometry/Mesh files' must list at least one .vtu, .vtk or .msh "
        "file for a mesh-file geometry");
  auto out = std::make_shared<MeshFiles>();
  for (const auto& f : files) {
    const std::string label = detail::file_name(
        std::filesystem::path(f).stem().string(),
        "parameter 'Geometry/Mesh files': '" + f + "' gives the resolution label (its stem)");
    if (out->paths.count(label))
      throw InputError("parameter 'Geometry/Mesh files': '" + out->paths.at(label) + "' and '" + f +
                       "' have the same stem '" + label + "' (the resolution label)");
    out->meshes[label] = mesh::read_hex_mesh(f);
    out->paths[label] = f;
    out->labels.push_back(label);
  }
  return out;
}

/// mesh-file: InputError unless every set the conditions name is defined, listing those that are.
void require_sets(const mesh::Problem& p, const std::string& file, const std::string& key,
                  const std::vector<std::string>& names) {
  for (const auto& name : names) {
    if (p.sets.count(name)) continue;
    std::string known;
    for (const auto& [n, s] : p.sets) known += (known.empty() ? "'" : ", '") + n + "'";
    throw InputError(
        "parameter '" + key + "': set '" + name + "' is not a set of mesh file '" + file +
        "' nor of 'Boundary/Sets' (defined: " + (known.empty() ? "none" : known) + ")");
  }
}

template <class Items>
std::vector<std::string> names_of(const Items& items) {
  std::vector<std::string> out;
  for (const auto& [name, value] : items) out.push_back(name);
  return out;
}

/// The sections of a run file, read; InputError naming the file and the entry otherwise.
RunSections read_sections(parameters::ParameterFile& file, const std::string& path) {
  RunSections::declare_parameters(file.prm());
  try {
    file.parse(path);  // unknown keys are errors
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
  // Read section by section; each refuses its own bad values in this order.
  RunSections in;
  in.study.parse_parameters(file.prm());
  in.geometry.parse_parameters(file.prm());
  in.material.parse_parameters(file.prm());
  mesh::validate(in.material.material());
  in.boundary.parse_parameters(file.prm());
  in.loads.parse_parameters(file.prm());
  in.reference.parse_parameters(file.prm());
  return in;
}

/// What a geometry reads from files, read (and checked) once, before any work.
struct GeometryInputs {
  std::shared_ptr<const MeshFiles> mesh_files;     ///< mesh-file
  std::shared_ptr<mesh::TriangleSurface> surface;  ///< surface
};

GeometryInputs read_geometry_inputs(const RunSections& in) {
  const auto& g = in.geometry;
  if (g.type == GeometryType::box || g.type == GeometryType::l_shape)
    for (int d = 0; d < 3; ++d)
      if (!(g.upper[d] > g.lower[d]))
        throw InputError("parameters 'Geometry/Lower corner' = '" + g.lower_text +
                         "' and 'Geometry/Upper corner' = '" + g.upper_text +
                         "': the upper corner must exceed the lower one along " + "xyz"[d]);
  if (g.type == GeometryType::voxel_mask) (void)mesh::read_voxel_mask(g.mask_file);
  GeometryInputs out;
  if (g.type == GeometryType::mesh_file) out.mesh_files = read_mesh_files(g.mesh_files);
  if (g.type == GeometryType::surface) {
    if (in.study.brick_sizes.empty())
      throw InputError("parameter 'Study/Brick sizes' must list at least one size for a surface");
    for (const auto& b : in.study.brick_sizes) {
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
    out.surface = std::make_shared<mesh::TriangleSurface>(mesh::read_surface(g.surface_file));
  }
  return out;
}

/// The study's resolution labels: "h=<size>" per brick size (surface), "mask", the mesh files'
/// stems, or the grids NXxNYxNZ.
std::vector<std::string> resolution_labels(const RunSections& in, const GeometryInputs& gi) {
  std::vector<std::string> out;
  switch (in.geometry.type) {
    case GeometryType::surface:
      for (const auto& b : in.study.brick_sizes) out.push_back("h=" + b);
      return out;
    case GeometryType::voxel_mask:
      return {"mask"};
    case GeometryType::mesh_file:
      return gi.mesh_files->labels;
    default:
      break;
  }
  if (in.study.resolutions.empty())
    throw InputError("parameter 'Study/Resolutions' must list at least one resolution");
  for (const auto& r : in.study.resolutions) mesh::parse_resolution(r);  // validate now
  return in.study.resolutions;
}

double characteristic_length(const RunSections& in, const GeometryInputs& gi) {
  auto extent = [](const Eigen::MatrixX3d& x) {
    return (x.colwise().maxCoeff() - x.colwise().minCoeff()).maxCoeff();
  };
  const auto& g = in.geometry;
  if (g.type == GeometryType::mapped_block) return extent(g.block_corners);
  if (g.type == GeometryType::mesh_file)
    return extent(gi.mesh_files->meshes.at(gi.mesh_files->labels.front()).mesh.nodes);
  return (g.upper - g.lower).maxCoeff();
}

/// The mesh of one resolution label (and a mesh file's sets).
void build_mesh(mesh::Problem& p, const RunSections& in, const GeometryInputs& gi,
                const std::string& label) {
  const auto& g = in.geometry;
  switch (g.type) {
    case GeometryType::box:
      p.mesh =
          mesh::build_hex_mesh(mesh::box_grid(g.lower, g.upper, mesh::parse_resolution(label)));
      return;
    case GeometryType::l_shape:
      p.mesh = mesh::build_hex_mesh(mesh::l_shape_grid(g.lower, g.upper, g.notch_x, g.notch_y,
                                                       mesh::parse_resolution(label)));
      return;
    case GeometryType::voxel_mask:
      p.mesh = mesh::build_hex_mesh(mesh::read_voxel_mask(g.mask_file));
      return;
    case GeometryType::mapped_block:
      p.mesh = mesh::mapped_block(g.block_corners, mesh::parse_resolution(label));
      return;
    case GeometryType::mesh_file: {
      const mesh::ImportedMesh& m = gi.mesh_files->meshes.at(label);
      p.mesh = m.mesh;
      p.sets = m.sets;
      return;
    }
    case GeometryType::surface:
      break;
  }
  double h = 0;
  try {
    h = std::stod(label.substr(2));
  } catch (...) {
  }
  if (!(h > 0))
    throw InputError("parameter 'Study/Brick sizes': '" + label.substr(2) + "' is not a size > 0");
  try {
    p.mesh = mesh::build_hex_mesh(mesh::voxelize(*gi.surface, Eigen::Vector3d::Constant(h)));
  } catch (const InputError& e) {
    throw InputError("surface '" + g.surface_file + "' at brick size " + label.substr(2) + ": " +
                     e.what());
  }
}

/// One set of 'Boundary/Sets': a mapped block's face 's1=0' ... 's3=1', or the boundary faces on
/// the plane 'axis=value'.
void add_set(mesh::Problem& p, const RunSections& in, const std::string& name,
             const std::string& plane) {
  const std::vector<std::string> words = split(plane, ' ');
  const std::string face = words.size() == 1 ? words.front() : "";
  if (face.size() == 4 && face[0] == 's' && face[2] == '=') {  // s1=0 ... s3=1
    if (in.geometry.type != GeometryType::mapped_block)
      throw InputError("parameter 'Boundary/Sets': set '" + name + "' names the block face '" +
                       face + "', which only a mapped-block geometry has");
    const auto faces = mesh::block_faces(p.mesh);
    const auto it = faces.find(face);
    if (it == faces.end())
      throw InputError("parameter 'Boundary/Sets': set '" + name + "' face '" + face +
                       "' is not one of s1=0, s1=1, s2=0, s2=1, s3=0, s3=1");
    p.sets[name] = it->second;
    return;
  }
  const auto eq = plane.find('=');
  const std::string axis = eq == std::string::npos ? "" : split(plane.substr(0, eq), ' ').front();
  if (eq == std::string::npos || (axis != "x" && axis != "y" && axis != "z"))
    throw InputError("parameter 'Boundary/Sets': set '" + name + "' plane '" + plane +
                     "' must be 'x=value', 'y=value' or 'z=value'");
  double value = 0;
  try {
    value = std::stod(plane.substr(eq + 1));
  } catch (...) {
    throw InputError("parameter 'Boundary/Sets': set '" + name + "' value '" +
                     plane.substr(eq + 1) + "' is not a number");
  }
  p.sets[name] = mesh::faces_on_plane(p.mesh, axis[0] - 'x', value);
}

/// The problem of one resolution label: mesh, material, sets, conditions and loads, validated.
mesh::Problem build_problem(const RunSections& in, const GeometryInputs& gi,
                            const std::string& label) {
  mesh::Problem p;
  build_mesh(p, in, gi, label);
  p.material = in.material.material();
  for (const auto& [name, plane] : in.boundary.sets) {
    if (gi.mesh_files && gi.mesh_files->meshes.at(label).sets.count(name))
      throw InputError("parameter 'Boundary/Sets': set '" + name +
                       "' is also a set of mesh file '" + gi.mesh_files->paths.at(label) +
                       "' (leave 'Boundary/Sets' empty to use the file's sets)");
    add_set(p, in, name, plane);
  }
  if (gi.mesh_files) {
    const std::string& file = gi.mesh_files->paths.at(label);
    require_sets(p, file, "Boundary/Clamped", in.boundary.clamped);
    require_sets(p, file, "Boundary/Prescribed displacement", names_of(in.boundary.prescribed));
    require_sets(p, file, "Loads/Traction resultant", names_of(in.loads.tractions));
  }
  for (const auto& c : in.boundary.clamped)
    p.dirichlet.push_back({c, {true, true, true}, Eigen::Vector3d::Zero()});
  for (const auto& [name, v] : in.boundary.prescribed)
    p.dirichlet.push_back({name, {true, true, true}, vec3(v, "Boundary/Prescribed displacement")});
  for (const auto& [name, v] : in.loads.tractions)
    p.tractions.push_back(
        {name, mesh::traction_for_resultant(p, name, vec3(v, "Loads/Traction resultant"))});
  if (in.loads.gravity.norm() > 0) p.gravity = in.loads.gravity;
  mesh::validate(p);
  return p;
}

}  // namespace

void print_default_parameters() {
  parameters::ParameterFile file;
  RunSections::declare_parameters(file.prm());
  file.print_prm(std::cout);
}

StructuralSpec read_parameter_file(const std::string& path, CommonOptions& opts) {
  parameters::ParameterFile file;
  const RunSections in = read_sections(file, path);
  const mesh::Material mat = in.material.material();
  StructuralSpec s;
  s.name = in.study.name;
  s.models = in.study.models;
  s.settings = in.study.model_options.settings;
  s.E = mat.E;
  s.nu = mat.nu;
  opts.reference_tolerance = in.reference.tolerance;
  opts.reference_max_dofs = in.reference.max_dofs;
  opts.large_load = in.study.large_load;
  const GeometryInputs gi = read_geometry_inputs(in);
  s.resolutions = resolution_labels(in, gi);
  s.characteristic_length = characteristic_length(in, gi);
  s.build = [in, gi](const std::string& label) { return build_problem(in, gi, label); };
  const std::string type_name = parameters::to_string(in.geometry.type);
  s.describe = [path, type_name](nlohmann::json& j) {
    j["parameter_file"] = path;
    j["geometry_type"] = type_name;
  };
  // The fully resolved parameters go into the record.
  const std::string resolved_text = file.short_json();
  s.finish = [resolved_text](const std::string&, nlohmann::json& j) {
    j["parameters"] = nlohmann::json::parse(resolved_text, nullptr, false);
  };
  return s;
}

void run_parameter_file(const std::string& path, const CommonOptions& o) {
  if (path.empty()) throw InputError("run: a parameter file is required (see --print-parameters)");
  CommonOptions opts = o;
  StructuralSpec s = read_parameter_file(path, opts);
  // A model option given on the command line overrides the file's.
  for (const models::ModelOption& m : registry::model_registry().options())
    if (o.model_settings.is_set(m)) s.settings.set(m, o.model_settings.value(m));
  run_structural(s, opts);
}

}  // namespace mssfem::experiments
