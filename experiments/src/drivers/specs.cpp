// The three structural studies of the paper, with geometry, boundary sets and loads fixed (the
// paper's Fig. 9, 11, 12) so that results are comparable across runs and models.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/results/results.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/experiments/drivers/transient.hpp"
#include "mssfem/experiments/results/result_set.hpp"
#include "mssfem/experiments/drivers/verification.hpp"

namespace mssfem::experiments {
namespace {

std::vector<std::string> resolutions_or(const CommonOptions& o,
                                        std::vector<mesh::Resolution> full,
                                        std::vector<mesh::Resolution> quick) {
  std::vector<std::string> out;
  for (const auto& r : !o.resolutions.empty() ? o.resolutions : (o.quick ? quick : full))
    out.push_back(std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]));
  return out;
}

// Base z = 0 clamped ("base"), uniform traction with the given resultant on the top z = top_z.
mesh::Problem clamped_base_top_traction(const mesh::VoxelGrid& grid, const mesh::Material& m,
                                        double top_z, const Eigen::Vector3d& resultant) {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(grid);
  p.material = m;
  p.sets["base"] = mesh::faces_on_plane(p.mesh, 2, 0.0);
  p.sets["top"] = mesh::faces_on_plane(p.mesh, 2, top_z);
  p.dirichlet.push_back({"base", {{true, true, true}}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"top", mesh::traction_for_resultant(p, "top", resultant)});
  return p;
}

}  // namespace

StructuralSpec shear_beam_spec(const CommonOptions& o) {
  // Fig. 9: box [0,0.1]x[0,0.1]x[0,0.3] m, base z = 0 clamped, uniform +x traction on the top
  // z = 0.3 with resultant 2e-6 N, E = 1 Pa, nu = 0.3.
  StructuralSpec s;
  s.name = "shear-beam";
  s.E = o.E.value_or(1.0);
  s.nu = o.nu.value_or(0.3);
  s.corrective = o.corrective.empty() ? "deformation" : o.corrective.front();
  s.mc_base = o.mc_base;
  s.resolutions = resolutions_or(o, {{2, 2, 6}, {4, 4, 12}, {8, 8, 24}, {16, 16, 48}},
                                 {{2, 2, 6}, {4, 4, 12}});
  s.characteristic_length = 0.3;
  s.large_load_factor = 25;  // resultant 5e-5 N
  const double E = s.E, nu = s.nu;
  s.build = [E, nu](const std::string& label) {
    return clamped_base_top_traction(
        mesh::box_grid({0, 0, 0}, {0.1, 0.1, 0.3}, mesh::parse_resolution(label)), {E, nu, 0.0},
        0.3, {2e-6, 0, 0});
  };
  s.describe = [](nlohmann::json& j) {
    j["geometry"] = "box [0,0.1]x[0,0.1]x[0,0.3] m";
    j["boundary"] = "base z=0 clamped";
    j["load"] = "uniform traction +x on top z=0.3, resultant 2e-6 N (200 uPa)";
  };
  return s;
}

StructuralSpec l_shape_spec(const CommonOptions& o) {
  // Fig. 11: footprint [0,4]^2 minus [2,4]^2 (x, y), z in [0,4] m, base clamped, uniform +x
  // traction on the L-shaped top with resultant 10 N, E = 1000 Pa, nu = 0.3, no gravity.
  StructuralSpec s;
  s.name = "l-shape";
  s.E = o.E.value_or(1000.0);
  s.nu = o.nu.value_or(0.3);
  s.corrective = o.corrective.empty() ? "deformation" : o.corrective.front();
  s.mc_base = o.mc_base;
  s.resolutions = resolutions_or(o, {{2, 2, 2}, {4, 4, 4}, {8, 8, 8}, {16, 16, 16}},
                                 {{2, 2, 2}, {4, 4, 4}});
  s.characteristic_length = 4.0;
  s.large_load_factor = 25;  // resultant 250 N
  const double E = s.E, nu = s.nu;
  s.build = [E, nu](const std::string& label) {
    return clamped_base_top_traction(
        mesh::l_shape_grid({0, 0, 0}, {4, 4, 4}, 2.0, 2.0, mesh::parse_resolution(label)),
        {E, nu, 0.0}, 4.0, {10.0, 0, 0});
  };
  s.describe = [](nlohmann::json& j) {
    j["geometry"] = "L footprint [0,4]^2 minus [2,4]^2 (x,y), extruded z in [0,4] m";
    j["boundary"] = "base z=0 clamped";
    j["load"] = "uniform traction +x on the L-shaped top z=4, resultant 10 N; no gravity";
  };
  return s;
}

StructuralSpec cantilever_spec(const CommonOptions& o) {
  // Fig. 12: box [0,0.4]x[0,0.1]x[0,0.1] m, x = 0 clamped, gravity -y, rho = 0.0125 kg/m^3,
  // g = 9.81 m/s^2, E = 1000 Pa, nu = 0.3.
  StructuralSpec s;
  s.name = "cantilever";
  s.E = o.E.value_or(1000.0);
  s.nu = o.nu.value_or(0.3);
  s.corrective = o.corrective.empty() ? "deformation" : o.corrective.front();
  s.mc_base = o.mc_base;
  s.resolutions = resolutions_or(o, {{4, 1, 1}, {8, 2, 2}, {16, 4, 4}, {32, 8, 8}},
                                 {{4, 1, 1}, {8, 2, 2}});
  s.characteristic_length = 0.1;
  s.large_load_factor = 160;  // rho g = 2.0 x 9.81 N/m^3: tip deflection ~20 % of the length
  const double E = s.E, nu = s.nu, rho = 0.0125, g = 9.81, L = 0.4, T = 0.1, H = 0.1;
  s.build = [E, nu, rho, g](const std::string& label) {
    const mesh::Resolution r = mesh::parse_resolution(label);
    mesh::Problem p;
    p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, r));
    p.material = {E, nu, rho};
    p.sets["clamped_end"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
    p.dirichlet.push_back({"clamped_end", {true, true, true}, Eigen::Vector3d::Zero()});
    p.gravity = Eigen::Vector3d(0, -g, 0);
    return p;
  };
  // Eq. (12) (nu = 0 Euler-Bernoulli): y(x) = q/(24 E I) (6 L^2 x^2 - 4 L x^3 + x^4), q = rho g A.
  const double q = rho * g * T * H, I = T * H * H * H / 12.0;
  const auto eq12 = [=](double x) { return q / (24 * E * I) * (6 * L * L * x * x - 4 * L * x * x * x + x * x * x * x); };
  const double G = mesh::Material{E, nu}.mu();
  const double tip_eb = q * L * L * L * L / (8 * E * I);
  const double tip_timoshenko = tip_eb + q * L * L / (2 * (5.0 / 6.0) * G * T * H);
  auto curve = std::make_shared<CsvTable>(std::vector<std::string>{
      "model", "resolution", "x", "uy_mean", "uy_ref_mean", "uy_eq12"});
  s.per_run = [curve, eq12](const std::string& model, const std::string& res, const mesh::Problem& p,
                            const Eigen::MatrixX3d& u, const Eigen::MatrixX3d& u_ref) {
    // Neutral-axis deflection: the mean u_y over each cross-section x = const (nodes).
    std::map<long long, std::array<double, 3>> by_x;  // key: x in nm -> (sum u, sum ref, count)
    for (int n = 0; n < p.mesh.num_nodes(); ++n) {
      auto& acc = by_x[std::llround(p.mesh.nodes(n, 0) * 1e9)];
      acc[0] += u(n, 1);
      acc[1] += u_ref(n, 1);
      acc[2] += 1;
    }
    for (const auto& [xk, acc] : by_x) {
      const double x = static_cast<double>(xk) * 1e-9;
      curve->add({model, res, x, acc[0] / acc[2], acc[1] / acc[2], -eq12(x)});
    }
  };
  s.finish = [curve, tip_eb, tip_timoshenko](const std::string& out, nlohmann::json& j) {
    curve->write(out + "/cantilever_neutral_axis.csv");
    j["beam_theory"] = {{"tip_euler_bernoulli_m", -tip_eb}, {"tip_timoshenko_m", -tip_timoshenko},
                        {"shear_correction", 5.0 / 6.0},
                        {"eq12", "y(x) = rho g A / (24 E I) (6 L^2 x^2 - 4 L x^3 + x^4)"}};
  };
  s.describe = [](nlohmann::json& j) {
    j["geometry"] = "box [0,0.4]x[0,0.1]x[0,0.1] m";
    j["boundary"] = "x=0 clamped";
    j["load"] = "gravity -y, rho = 0.0125 kg/m^3, g = 9.81 m/s^2";
  };
  return s;
}

nlohmann::json options_json(const CommonOptions& o) {
  std::vector<std::string> res;
  for (const auto& r : o.resolutions)
    res.push_back(std::to_string(r[0]) + "x" + std::to_string(r[1]) + "x" + std::to_string(r[2]));
  nlohmann::json j = {{"models", o.models},
                      {"corrective", o.corrective},
                      {"mc_base", o.mc_base},
                      {"resolutions", res},
                      {"quick", o.quick},
                      {"all", o.all},
                      {"node_files", o.node_files},
                      {"large_load", o.large_load},
                      {"reference_tolerance", o.reference_tolerance},
                      {"reference_max_dofs", o.reference_max_dofs}};
  j["E"] = o.E ? nlohmann::json(*o.E) : nlohmann::json(nullptr);
  j["nu"] = o.nu ? nlohmann::json(*o.nu) : nlohmann::json(nullptr);
  if (o.distributed) j["distributed"] = true;  // absent for serial runs (older records match)
  return j;
}

namespace {
/// Same commit (clean), same options, and every file of the set as its record lists it; else
/// false with *why set when the record exists but a file does not match.
bool up_to_date(const std::string& json_path, const CommonOptions& o, std::string* why) {
  const std::string commit = commit_id();
  if (commit.find("dirty") != std::string::npos || commit == "unknown") return false;
  std::ifstream f(json_path);
  if (!f) return false;
  const nlohmann::json j = nlohmann::json::parse(f, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || j.value("commit", "") != commit || !j.contains("options") ||
      j["options"] != options_json(o))
    return false;
  return result_set_intact(json_path, why);
}

}  // namespace

const std::vector<std::pair<std::string, StudyRun>>& studies() {
  static const std::vector<std::pair<std::string, StudyRun>> table = {
      {"table1", run_table1},
      {"tensile", run_tensile},
      {"shear-element", run_shear_element},
      {"shear-beam", [](const CommonOptions& s) { run_structural(shear_beam_spec(s), s); }},
      {"l-shape", [](const CommonOptions& s) { run_structural(l_shape_spec(s), s); }},
      {"cantilever", [](const CommonOptions& s) { run_structural(cantilever_spec(s), s); }},
      {"poisson", run_poisson},
      {"verification", run_verification},
      {"modal", run_modal},
      {"transient", run_transient},
  };
  return table;
}

void run_reproduce(const CommonOptions& o, bool force) {
  for (const auto& [name, run_study] : studies()) {
    const StudyRun& run = run_study;
    std::string why;
    if (!force && up_to_date(o.out + "/" + name + ".json", o, &why)) {
      std::fprintf(stderr, "reproduce: %s is up to date (same options and commit, every file as recorded), skipped\n", name.c_str());
      continue;
    }
    if (!why.empty()) std::fprintf(stderr, "reproduce: rerunning %s: %s\n", name.c_str(), why.c_str());
    write_result_set(o.out, name, [&](const std::string& staging) {  // under the command's lock
      CommonOptions staged = o;
      staged.out = staging;
      run(staged);
    });
  }
}

}  // namespace mssfem::experiments
