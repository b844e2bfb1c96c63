// Studies at small resolutions: CSV columns, the paper's closed forms, convergence with
// resolution and reproducibility.
#include <gtest/gtest.h>

#include <cmath>

#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "test_util.hpp"

using namespace mssfem;
using namespace mssfem::experiments;
using test_util::read_csv;

namespace {
CommonOptions quick(const std::string& name) {
  set_progress_quiet(true);
  CommonOptions o;
  o.out = test_util::fresh_dir(name);
  o.quick = true;
  return o;
}
}  // namespace

TEST(Studies, Table1MatchesClosedFormsToFourDigits) {
  const CommonOptions o = quick("table1");
  run_table1(o);
  const auto t = read_csv(o.out + "/table1.csv");
  ASSERT_EQ(t.header, (std::vector<std::string>{"model", "nu_input", "E_input", "nu_measured",
                                                "E_measured"}));
  int vg = 0, baudet = 0;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const double nu = t.num(r, "nu_input"), E = t.num(r, "E_input");
    if (t.rows[r].at("model") == "vangelder") {
      // model.md section 2: E = E_VG (nu-3) / (2 (nu^2 - nu - 2)), nu_measured = 1 / (2 - nu).
      EXPECT_NEAR(t.num(r, "E_measured") / E, 0.5 * (nu - 3) / (nu * nu - nu - 2), 5e-5) << nu;
      EXPECT_NEAR(t.num(r, "nu_measured"), 1.0 / (2.0 - nu), 5e-5) << nu;
      ++vg;
    } else {
      // The Baudet 2D element with corrective forces is exact at infinitesimal strain
      // (F = 1e-6 E: geometric nonlinearity ~1e-6 relative).
      EXPECT_NEAR(t.num(r, "E_measured") / E, 1.0, 1e-5) << nu;
      EXPECT_NEAR(t.num(r, "nu_measured"), nu, 1e-5) << nu;
      ++baudet;
    }
  }
  EXPECT_EQ(vg, 9);
  EXPECT_EQ(baudet, 9);
}

TEST(Studies, TensileDeformationRuleWithinOnePercentAtOnePercent) {
  const CommonOptions o = quick("tensile");
  run_tensile(o);
  const auto t = read_csv(o.out + "/tensile.csv");
  ASSERT_EQ(t.header,
            (std::vector<std::string>{"model", "corrective", "nu", "E", "strain", "E_measured",
                                      "nu_measured", "E_error", "nu_error", "stretch", "P_svk",
                                      "P_neo_hookean", "E_error_svk", "E_error_neo_hookean"}));
  for (size_t r = 0; r < t.rows.size(); ++r) {
    // The finite-strain columns: SVK's uniaxial nominal stress E s (s^2 - 1) / 2 at the stretch
    // s = 1 + eta/L the model reached, and the E error against it, F / P_svk - 1 (F = E strain).
    const double s = t.num(r, "stretch"), E = t.num(r, "E");
    EXPECT_NEAR(t.num(r, "P_svk"), E * s * (s * s - 1) / 2, 1e-12 * E);
    EXPECT_NEAR(t.num(r, "E_error_svk"), E * t.num(r, "strain") / t.num(r, "P_svk") - 1, 1e-12);
    // Both laws agree with linear elasticity to first order in the strain.
    EXPECT_NEAR(t.num(r, "P_neo_hookean") / (E * (s - 1)), 1, 3 * (s - 1));
  }
  int checked = 0;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    if (t.rows[r].at("corrective") != "deformation" || std::abs(t.num(r, "strain") - 0.01) > 1e-12)
      continue;
    EXPECT_LT(std::abs(t.num(r, "E_error")), 0.01)
        << t.rows[r].at("model") << " nu " << t.rows[r].at("nu");
    EXPECT_LT(std::abs(t.num(r, "nu_error")), 0.01)
        << t.rows[r].at("model") << " nu " << t.rows[r].at("nu");
    ++checked;
  }
  EXPECT_EQ(checked, 4);  // {cube, 2x2x2 block} x nu {0.3, 0.49}
  // The paper: a block has the same error as one element (same strain, rule and nu).
  std::map<std::string, double> by_case;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const std::string key =
        t.rows[r].at("corrective") + t.rows[r].at("nu") + t.rows[r].at("strain");
    if (t.rows[r].at("model") == "baudet") by_case[key] = t.num(r, "E_error");
  }
  for (size_t r = 0; r < t.rows.size(); ++r) {
    if (t.rows[r].at("model") == "baudet") continue;
    const std::string key =
        t.rows[r].at("corrective") + t.rows[r].at("nu") + t.rows[r].at("strain");
    EXPECT_NEAR(t.num(r, "E_error"), by_case.at(key), 1e-6) << key;
  }
}

TEST(Studies, ShearElementColumnsAndSmallAngleExactness) {
  const CommonOptions o = quick("shear");
  run_shear_element(o);
  const auto t = read_csv(o.out + "/shear-element.csv");
  ASSERT_EQ(t.header, (std::vector<std::string>{"model", "corrective", "nu", "E", "angle_deg",
                                                "G_measured", "G_error"}));
  for (size_t r = 0; r < t.rows.size(); ++r) {
    // The cube's G is exact at infinitesimal shear; the finite-angle error grows like angle^2,
    // ~2.7e-4 at 1 deg for nu = 0.3 (deformation rule): bound 0.5 % at 0.5 deg for every rule.
    if (std::abs(t.num(r, "angle_deg") - 0.5) < 1e-12) {
      EXPECT_LT(std::abs(t.num(r, "G_error")), 5e-3);
    }
  }
}

namespace {
// Mean per-node error of `model` by resolution, in file order (coarsest first).
std::vector<double> mean_errors(const test_util::Csv& t, const std::string& model) {
  std::vector<double> v;
  for (size_t r = 0; r < t.rows.size(); ++r)
    if (t.rows[r].at("model") == model) v.push_back(t.num(r, "mean_rel"));
  return v;
}

void check_structural(const StructuralSpec& spec, const CommonOptions& o) {
  run_structural(spec, o);
  const auto t = read_csv(o.out + "/" + spec.name + ".csv");
  ASSERT_EQ(t.header,
            (std::vector<std::string>{"model", "resolution", "nodes", "mean_rel", "sd_rel",
                                      "max_rel", "mean_nrm", "sd_nrm", "max_nrm", "solve_s"}));
  for (const std::string model : {"baudet", "vangelder", "fem-q1"}) {
    const auto e = mean_errors(t, model);
    ASSERT_EQ(e.size(), 2u) << model;
    if (model != "vangelder") {  // the Van Gelder baseline is not required to converge
      EXPECT_LT(e[1], 0.8 * e[0]) << spec.name << " " << model
                                  << ": error must decrease with resolution";
    }
  }
  const auto nodes = read_csv(o.out + "/" + spec.name + "_baudet_" + spec.resolutions[0] + ".csv");
  EXPECT_EQ(nodes.header, (std::vector<std::string>{"x", "y", "z", "ux", "uy", "uz", "ux_ref",
                                                    "uy_ref", "uz_ref", "err_rel", "err_nrm"}));
  EXPECT_TRUE(std::filesystem::exists(o.out + "/" + spec.name + ".json"));
  EXPECT_TRUE(
      std::filesystem::exists(o.out + "/" + spec.name + "_baudet_" + spec.resolutions[0] + ".vtu"));
}
}  // namespace

TEST(Studies, ShearBeamConvergesAndReruns) {
  CommonOptions o = quick("shear_beam");
  o.large_load = false;
  check_structural(shear_beam_spec(o), o);
  // Same inputs, same numbers: per-node files byte-identical; the summary identical but for
  // its wall-clock column solve_s.
  const std::string first = test_util::slurp(o.out + "/shear-beam_baudet_4x4x12.csv");
  auto summary = read_csv(o.out + "/shear-beam.csv");
  CommonOptions again = o;
  again.out = test_util::fresh_dir("shear_beam_again");
  run_structural(shear_beam_spec(again), again);
  EXPECT_EQ(first, test_util::slurp(again.out + "/shear-beam_baudet_4x4x12.csv"));
  auto summary2 = read_csv(again.out + "/shear-beam.csv");
  ASSERT_EQ(summary.rows.size(), summary2.rows.size());
  for (size_t r = 0; r < summary.rows.size(); ++r) {
    summary.rows[r].erase("solve_s");
    summary2.rows[r].erase("solve_s");
    EXPECT_EQ(summary.rows[r], summary2.rows[r]);
  }
}

TEST(Studies, LShapeConverges) {
  CommonOptions o = quick("l_shape");
  o.large_load = false;
  check_structural(l_shape_spec(o), o);
}

TEST(Studies, CantileverConvergesWithNeutralAxisAndLargeLoad) {
  CommonOptions o = quick("cantilever");
  check_structural(cantilever_spec(o), o);
  const auto curve = read_csv(o.out + "/cantilever_neutral_axis.csv");
  EXPECT_EQ(curve.header, (std::vector<std::string>{"model", "resolution", "x", "uy_mean",
                                                    "uy_ref_mean", "uy_eq12"}));
  // At the tip, eq. (12) is Euler-Bernoulli rho g A L^4 / (8 E I) = 4.7088e-4 m.
  for (size_t r = 0; r < curve.rows.size(); ++r)
    if (std::abs(curve.num(r, "x") - 0.4) < 1e-12) {
      EXPECT_NEAR(curve.num(r, "uy_eq12"), -4.7088e-4, 1e-8);
    }
  // Every geometrically nonlinear model at both resolutions, and the scaled linear reference
  // as a row of its own; the small-strain models are skipped.
  const auto large = read_csv(o.out + "/cantilever_large.csv");
  size_t nonlinear = 0;
  for (const auto& e : registry::model_registry().entries()) nonlinear += e.geometrically_nonlinear ? 1 : 0;
  EXPECT_EQ(nonlinear,
            6u);  // baudet, vangelder, springs-volume, springs-fitted, mss-mc, fem-q1-svk
  EXPECT_EQ(large.rows.size(), 2 * nonlinear + 2);
  for (size_t r = 0; r < large.rows.size(); ++r) {
    const std::string m = large.rows[r].at("model");
    if (m == "linear-reference") {
      // At 160x the study's load (tip deflection ~20 % of the length) linear theory misses the
      // finite rotation: several percent per node against the finite-strain reference.
      EXPECT_GT(large.num(r, "mean_rel"), 0.02);
      continue;
    }
    EXPECT_TRUE(registry::model_registry().at(m).geometrically_nonlinear) << m;
  }
  // The finite-strain reference is recorded with its law, load factor and convergence table.
  const auto j = nlohmann::json::parse(test_util::slurp(o.out + "/cantilever.json"));
  const auto& fs = j.at("large_load_reference");
  EXPECT_EQ(fs.at("law"), "svk");
  EXPECT_EQ(fs.at("load_factor"), 160.0);
  // --quick stops its refinement at 4000 DOFs (Q3 r1 here): within 1 %, not yet the 0.1 %.
  EXPECT_LT(fs.at("final_change").get<double>(), 1e-2);
  EXPECT_EQ(fs.at("converged").get<bool>(), fs.at("final_change").get<double>() < 1e-3);
  EXPECT_GE(fs.at("convergence_table").size(), 2u);
}

TEST(Studies, PoissonShowsVolumetricLockingOfQ1Only) {
  CommonOptions o = quick("poisson");
  run_poisson(o);
  const auto t = read_csv(o.out + "/poisson.csv");
  ASSERT_EQ(t.header, (std::vector<std::string>{"study", "nu", "model", "resolution", "nodes",
                                                "mean_rel", "sd_rel", "max_rel", "mean_nrm",
                                                "sd_nrm", "max_nrm", "solve_s"}));
  // quick: nu in {0.3, 0.49} x (cantilever 4x1x1, 8x2x2; shear beam 2x2x6) x every model.
  EXPECT_EQ(t.rows.size(), 2 * 3 * mssfem::registry::model_registry().entries().size());
  auto err = [&](const std::string& model, const std::string& nu) {
    for (size_t r = 0; r < t.rows.size(); ++r)
      if (t.rows[r].at("study") == "cantilever" && t.rows[r].at("resolution") == "8x2x2" &&
          t.rows[r].at("model") == model && t.rows[r].at("nu") == nu)
        return t.num(r, "mean_nrm");
    ADD_FAILURE() << model << " at nu = " << nu << " missing";
    return 1.0;
  };
  // From nu = 0.3 to 0.49 lambda / mu grows from 1.5 to 49: Q1's eight dilatation constraints per
  // brick lock it (measured 3.5x its error), B-bar's one mean dilatation does not (1.15x), and
  // the spring brick has no incompressibility constraint at all (0.94x).
  EXPECT_GT(err("fem-q1", "0.49"), 2.0 * err("fem-q1", "0.3"));
  EXPECT_LT(err("fem-q1-bbar", "0.49"), 1.5 * err("fem-q1-bbar", "0.3"));
  EXPECT_LT(err("springs-volume", "0.49"), 1.2 * err("springs-volume", "0.3"));
  EXPECT_TRUE(std::filesystem::exists(o.out + "/poisson.json"));
}
