// Single-element studies: Table 1 (Van Gelder 2D vs Baudet 2D), tensile (Fig. 7, 8) and shear
// (Fig. 10). Measured quantities as in model.md sections 2 and 7.
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/results/results.hpp"
#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::experiments {
namespace {

constexpr double kSmallStrain = 1e-6;  // Table 1 is a linear (infinitesimal) measurement

using mss::CorrectiveRule;

std::vector<CorrectiveRule> rules_or(const CommonOptions& o, std::vector<CorrectiveRule> d) {
  return o.rules.empty() ? d : o.rules;
}

std::vector<std::string> rule_names(const std::vector<CorrectiveRule>& rules) {
  std::vector<std::string> out;
  for (const CorrectiveRule r : rules) out.emplace_back(mss::kCorrectiveRules.name(r));
  return out;
}

// ---- Table 1 (model.md section 2) ---------------------------------------------------------
struct PlaneMeasure {
  double E = 0, nu = 0;
};

// 1 x 1 square, unit thickness: base nodes u_y = 0 (free in x), one x-pin, F/2 up on each top
// node. E = (F/l0)/(eta/h0), nu = (2 delta/l0)/(eta/h0) with eta the top's mean rise and
// 2 delta the mean width contraction.
PlaneMeasure measure_plane(mss::ForceModel& model, const std::vector<int>& base,
                           const std::vector<int>& top, const std::vector<int>& left,
                           const std::vector<int>& right, int x_pin, double F) {
  const int n = model.num_nodes();
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * n);
  for (int t : top) f[3 * t + 1] = F / static_cast<double>(top.size());
  std::map<int, double> bc;
  for (int b : base) bc[3 * b + 1] = 0.0;
  bc[3 * x_pin] = 0.0;
  const mss::StaticResult r = mss::solve_static(model, f, bc);
  const auto mean = [&](const std::vector<int>& ids, int c) {
    double s = 0;
    for (int i : ids) s += r.displacements(i, c);
    return s / static_cast<double>(ids.size());
  };
  const double eta = mean(top, 1) - mean(base, 1);
  const double contraction = mean(left, 0) - mean(right, 0);  // = 2 delta
  return {F / eta, contraction / eta};
}

}  // namespace

void run_table1(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  CsvTable t({"model", "nu_input", "E_input", "nu_measured", "E_measured"});
  const std::vector<double> E_set = {1.0, 100.0, 1000.0};
  // Van Gelder's own Table 1 uses nu_VG = 0.5, admissible for eq. (1) in plane stress; the Baudet
  // element needs nu < 0.5 (model.md section 1), so its last row uses 0.49.
  const std::vector<double> nu_vg = {0.0, 0.25, 0.5}, nu_baudet = {0.0, 0.25, 0.49};
  Progress progress("table1", static_cast<int>(E_set.size() * 6));
  for (double E : E_set) {
    for (double nu : nu_vg) {
      Eigen::MatrixX2d nodes(5, 2);
      nodes << 0, 0, 1, 0, 0, 1, 1, 1, 0.5, 0.5;
      Eigen::MatrixX3i tris(4, 3);
      tris << 0, 1, 4, 1, 3, 4, 3, 2, 4, 2, 0, 4;
      auto model = mss::make_vangelder_model_2d(nodes, tris, {E, nu, 0.0});
      const PlaneMeasure m =
          measure_plane(*model, {0, 1}, {2, 3}, {0, 2}, {1, 3}, 4, kSmallStrain * E);
      t.add({std::string("vangelder"), nu, E, m.nu, m.E});
      progress.step("vangelder nu=" + format_number(nu) + " E=" + format_number(E));
    }
    for (double nu : nu_baudet) {
      auto model = mss::make_baudet_model_2d(mss::rect_grid(1.0, 1.0, 1, 1), {E, nu, 0.0},
                                             mss::CorrectiveRule::deformation);
      const PlaneMeasure m =
          measure_plane(*model, {0, 1}, {2, 3}, {0, 2}, {1, 3}, 0, kSmallStrain * E);
      t.add({std::string("baudet"), nu, E, m.nu, m.E});
      progress.step("baudet nu=" + format_number(nu) + " E=" + format_number(E));
    }
  }
  t.write(o.out + "/table1.csv");
  nlohmann::json j = run_record("table1");
  j["options"] = options_json(o);
  j["inputs"] = {
      {"geometry", "1 x 1 square, unit thickness"},
      {"vangelder_mesh", "4 triangles around a centre node (eq. 1)"},
      {"baudet_mesh", "one rectangle, 4 edges + 2 diagonals (eq. 3), corrective rule deformation"},
      {"boundary",
       "base nodes u_y = 0 free in x; centre (Van Gelder) or node 0 (Baudet) u_x = 0; F/2 up on "
       "each top node"},
      {"load", "F = 1e-6 E (infinitesimal)"},
      {"E", E_set},
      {"nu_vangelder", nu_vg},
      {"nu_baudet", nu_baudet}};
  write_json(o.out + "/table1.json", j);
}

// ---- Tensile (Fig. 7, 8) and shear (Fig. 10) ----------------------------------------------
namespace {

struct TensileCase {
  mesh::Problem problem;
  std::vector<int> x_face, y_face, z_face;  // nodes on x = L, y = L, z = L
};

// Unit cube or n^3 block of [0,1]^3 with symmetry planes x = 0, y = 0, z = 0 (u_i = 0 on the
// nodes of plane i), free lateral contraction, traction +x on x = 1.
TensileCase tensile_case(int n, const mesh::Material& mat) {
  TensileCase c;
  auto& p = c.problem;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {1, 1, 1}, {n, n, n}));
  p.material = mat;
  for (int d = 0; d < 3; ++d) {
    const std::string name = std::string("sym_") + "xyz"[d];
    p.sets[name] = mesh::faces_on_plane(p.mesh, d, 0.0);
    std::array<bool, 3> comp = {false, false, false};
    comp[static_cast<size_t>(d)] = true;
    p.dirichlet.push_back({name, comp, Eigen::Vector3d::Zero()});
  }
  p.sets["pulled"] = mesh::faces_on_plane(p.mesh, 0, 1.0);
  c.x_face = p.sets["pulled"].nodes;
  c.y_face = mesh::faces_on_plane(p.mesh, 1, 1.0).nodes;
  c.z_face = mesh::faces_on_plane(p.mesh, 2, 1.0).nodes;
  return c;
}

double mean_component(const Eigen::MatrixX3d& u, const std::vector<int>& ids, int c) {
  double s = 0;
  for (int i : ids) s += u(i, c);
  return s / static_cast<double>(ids.size());
}

// One rule and material of the tensile study: a row per percent of strain, force-controlled in
// 1 % load steps.
void tensile_rows(CsvTable& t, int n, const std::string& model_name, CorrectiveRule rule, double E,
                  double nu, int max_percent) {
  const std::string rule_name = mss::kCorrectiveRules.name(rule);
  TensileCase c = tensile_case(n, {E, nu, 0.0});
  mss::ModelOptions mo;
  mo.rule = rule;
  auto model = mss::make_model(c.problem.mesh, c.problem.material, mo);
  const auto bc = mesh::dirichlet_dofs(c.problem);
  for (int pct = 1; pct <= max_percent; ++pct) {
    // Force-controlled: nominal stress E * strain on the rest area 1 m^2.
    const double F = E * pct / 100.0;
    c.problem.tractions = {{"pulled", Eigen::Vector3d(F, 0, 0)}};
    if (rule == mss::CorrectiveRule::applied) {
      // F_i is the applied load carried through each brick's face (paper's convention).
      mo.applied_face_forces = Eigen::MatrixX3d::Zero(c.problem.mesh.num_bricks(), 3);
      mo.applied_face_forces.col(0).setConstant(F / (n * n));
      model = mss::make_model(c.problem.mesh, c.problem.material, mo);
    }
    const Eigen::VectorXd f = mss::flatten(mesh::consistent_nodal_loads(c.problem));
    mss::StaticOptions so;
    so.load_steps = pct;  // 1 % increments, as the paper's quasi-static stretch
    const mss::StaticResult r = mss::solve_static(*model, f, bc, so);
    const double eta = mean_component(r.displacements, c.x_face, 0);  // L = 1
    const double lateral = 0.5 * (mean_component(r.displacements, c.y_face, 1) +
                                  mean_component(r.displacements, c.z_face, 2));
    const double E_meas = F / eta;
    const double nu_meas = -lateral / eta;
    // Finite strain: the nominal stress the closed-form uniaxial SVK and neo-Hookean
    // laws need for the stretch the model reached; E error against each law is the
    // ratio of secant stiffnesses, F / P_law(stretch) - 1.
    const double stretch = 1 + eta;
    const double P_svk =
        materials::uniaxial_stress(materials::HyperelasticLaw::svk, E, nu, stretch).nominal_stress;
    const double P_nh =
        materials::uniaxial_stress(materials::HyperelasticLaw::neo_hookean, E, nu, stretch)
            .nominal_stress;
    t.add({model_name, rule_name, nu, E, pct / 100.0, E_meas, nu_meas, E_meas / E - 1.0,
           nu_meas / nu - 1.0, stretch, P_svk, P_nh, F / P_svk - 1.0, F / P_nh - 1.0});
  }
}

}  // namespace

void run_tensile(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  const std::vector<double> nu_set =
      o.nu ? std::vector<double>{*o.nu}
           : (o.quick ? std::vector<double>{0.3, 0.49}
                      : std::vector<double>{0.1, 0.2, 0.25, 0.3, 0.4, 0.49});
  const std::vector<double> E_set =
      o.E ? std::vector<double>{*o.E}
          : (o.quick ? std::vector<double>{1e3} : std::vector<double>{100, 1e3, 1e5});
  const std::vector<CorrectiveRule> rules =
      rules_or(o, {CorrectiveRule::deformation, CorrectiveRule::trace, CorrectiveRule::applied,
                   CorrectiveRule::none});
  const int max_percent = o.quick ? 5 : 20;
  // The block (paper: "same error as one element") at one E: the spring model is linear in E.
  const std::vector<int> blocks = o.quick ? std::vector<int>{1, 2} : std::vector<int>{1, 4};
  CsvTable t({"model", "corrective", "nu", "E", "strain", "E_measured", "nu_measured", "E_error",
              "nu_error", "stretch", "P_svk", "P_neo_hookean", "E_error_svk",
              "E_error_neo_hookean"});
  int total = 0;
  for (int n : blocks)
    total += static_cast<int>(nu_set.size() * rules.size() * (n == 1 ? E_set.size() : 1));
  Progress progress("tensile", total);
  for (int n : blocks) {
    const std::string model_name =
        n == 1 ? "baudet"
               : "baudet-" + std::to_string(n) + "x" + std::to_string(n) + "x" + std::to_string(n);
    for (const CorrectiveRule rule : rules) {
      const std::string rule_name = mss::kCorrectiveRules.name(rule);
      for (double E : (n == 1 ? E_set : std::vector<double>{E_set.front()})) {
        for (double nu : nu_set) {
          tensile_rows(t, n, model_name, rule, E, nu, max_percent);
          progress.step(model_name + " " + rule_name + " nu=" + format_number(nu) +
                        " E=" + format_number(E));
        }
      }
    }
  }
  t.write(o.out + "/tensile.csv");
  nlohmann::json j = run_record("tensile");
  j["options"] = options_json(o);
  j["inputs"] = {
      {"geometry", "unit cube [0,1]^3 m, one brick and an n^3 block"},
      {"blocks", blocks},
      {"boundary", "symmetry planes x=0, y=0, z=0 (normal component fixed)"},
      {"load", "force-controlled traction +x on x=1, F = E * strain, 1 % load steps"},
      {"strain_max", max_percent / 100.0},
      {"nu", nu_set},
      {"E", E_set},
      {"corrective", rule_names(rules)},
      {"measures", "E = (F/A)/(eta/L), nu = -(lateral/L)/(eta/L), engineering (model.md 7)"},
      {"finite_strain",
       "P_svk, P_neo_hookean: closed-form uniaxial nominal stress of "
       "each law (same E, nu) at the model's stretch 1 + eta/L; "
       "E_error_<law> = (F/A) / P_<law> - 1 (docs/finite_strain.md)"}};
  write_json(o.out + "/tensile.json", j);
}

void run_shear_element(const CommonOptions& o) {
  std::filesystem::create_directories(o.out);
  const std::vector<double> nu_set =
      o.nu ? std::vector<double>{*o.nu}
           : (o.quick ? std::vector<double>{0.3, 0.49}
                      : std::vector<double>{0.1, 0.2, 0.25, 0.3, 0.4, 0.49});
  const double E = o.E.value_or(1000.0);
  const std::vector<CorrectiveRule> rules =
      rules_or(o, {CorrectiveRule::deformation, CorrectiveRule::trace, CorrectiveRule::none});
  const int max_half_degrees = o.quick ? 4 : 20;
  CsvTable t({"model", "corrective", "nu", "E", "angle_deg", "G_measured", "G_error"});
  Progress progress("shear-element", static_cast<int>(nu_set.size() * rules.size()));
  const mesh::HexMesh cube = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {1, 1, 1}, {1, 1, 1}));
  for (const CorrectiveRule rule : rules) {
    const std::string rule_name = mss::kCorrectiveRules.name(rule);
    for (double nu : nu_set) {
      mss::ModelOptions mo;
      mo.rule = rule;
      auto model = mss::make_model(cube, {E, nu, 0.0}, mo);
      const double G = E / (2.0 * (1.0 + nu));
      for (int h = 1; h <= max_half_degrees; ++h) {
        const double angle = 0.5 * h;
        const double gamma = std::tan(angle * M_PI / 180.0);
        // Imposed affine shear u = (gamma z, 0, 0) on every corner; tau = top reaction / area.
        Eigen::VectorXd x = model->rest_positions();
        for (int a = 0; a < 8; ++a) x[3 * a] += gamma * x[3 * a + 2];
        const Eigen::VectorXd f = model->forces(x);
        double tau = 0;
        for (int a = 4; a < 8; ++a) tau -= f[3 * a];  // external force balancing the springs
        const double G_meas = tau / gamma;
        t.add({std::string("baudet"), rule_name, nu, E, angle, G_meas, G_meas / G - 1.0});
      }
      progress.step(rule_name + " nu=" + format_number(nu));
    }
  }
  t.write(o.out + "/shear-element.csv");
  nlohmann::json j = run_record("shear-element");
  j["options"] = options_json(o);
  j["inputs"] = {
      {"geometry", "unit cube, one brick"},
      {"load", "imposed affine shear u = (tan(alpha) z, 0, 0) on all corners, alpha 0.5..10 deg"},
      {"measure", "G = tau / tan(alpha), tau = x-force on the top face / rest area"},
      {"E", E},
      {"nu", nu_set},
      {"corrective", rule_names(rules)}};
  write_json(o.out + "/shear-element.json", j);
}

}  // namespace mssfem::experiments
