// The three structural studies of the paper, with geometry, boundary sets and loads fixed (the
// paper's Fig. 9, 11, 12) so that results are comparable across runs and models.
#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/results/results.hpp"

namespace mssfem::experiments {
namespace {

std::vector<std::string> resolutions_or(const CommonOptions& o, std::vector<mesh::Resolution> full,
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

/// What every structural study takes from the options: E and nu (or its defaults), the models'
/// options, the resolutions (or its full / quick lists).
StructuralSpec spec_of(const CommonOptions& o, const char* name, double default_E,
                       std::vector<mesh::Resolution> full, std::vector<mesh::Resolution> quick,
                       double characteristic_length, double large_load_factor) {
  StructuralSpec s;
  s.name = name;
  s.E = o.E.value_or(default_E);
  s.nu = o.nu.value_or(0.3);
  s.settings = o.model_settings;
  s.resolutions = resolutions_or(o, std::move(full), std::move(quick));
  s.characteristic_length = characteristic_length;
  s.large_load_factor = large_load_factor;
  return s;
}

}  // namespace

StructuralSpec shear_beam_spec(const CommonOptions& o) {
  // Fig. 9: box [0,0.1]x[0,0.1]x[0,0.3] m, base z = 0 clamped, uniform +x traction on the top
  // z = 0.3 with resultant 2e-6 N, E = 1 Pa, nu = 0.3.
  // The large load: resultant 5e-5 N.
  StructuralSpec s =
      spec_of(o, "shear-beam", 1.0, {{2, 2, 6}, {4, 4, 12}, {8, 8, 24}, {16, 16, 48}},
              {{2, 2, 6}, {4, 4, 12}}, 0.3, 25);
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
  // The large load: resultant 250 N.
  StructuralSpec s = spec_of(o, "l-shape", 1000.0, {{2, 2, 2}, {4, 4, 4}, {8, 8, 8}, {16, 16, 16}},
                             {{2, 2, 2}, {4, 4, 4}}, 4.0, 25);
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
  // The large load: rho g = 2.0 x 9.81 N/m^3, tip deflection ~20 % of the length.
  StructuralSpec s =
      spec_of(o, "cantilever", 1000.0, {{4, 1, 1}, {8, 2, 2}, {16, 4, 4}, {32, 8, 8}},
              {{4, 1, 1}, {8, 2, 2}}, 0.1, 160);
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
  const auto eq12 = [=](double x) {
    return q / (24 * E * I) * (6 * L * L * x * x - 4 * L * x * x * x + x * x * x * x);
  };
  const double G = mesh::Material{E, nu}.mu();
  const double tip_eb = q * L * L * L * L / (8 * E * I);
  const double tip_timoshenko = tip_eb + q * L * L / (2 * (5.0 / 6.0) * G * T * H);
  auto curve = std::make_shared<CsvTable>(
      std::vector<std::string>{"model", "resolution", "x", "uy_mean", "uy_ref_mean", "uy_eq12"});
  s.per_run = [curve, eq12](const std::string& model, const std::string& res,
                            const mesh::Problem& p, const Eigen::MatrixX3d& u,
                            const Eigen::MatrixX3d& u_ref) {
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
    j["beam_theory"] = {{"tip_euler_bernoulli_m", -tip_eb},
                        {"tip_timoshenko_m", -tip_timoshenko},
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

}  // namespace mssfem::experiments
