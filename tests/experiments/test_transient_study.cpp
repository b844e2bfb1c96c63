// The transient study's period measure, the registry's transient runs
// (energy conservation, mass/integrator refusals) and a quick study run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "mssfem/experiments/drivers/modal.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/experiments/drivers/transient.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments {
namespace {

TEST(TransientStudy, Period) {
  const double T = 0.37;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(2001, 0.0, 3.1 * T), u(2001);
  for (Eigen::Index k = 0; k < t.size(); ++k)
    u(k) = -0.2 + std::sin(2 * std::numbers::pi * t(k) / T) + 0.05 * std::sin(14 * t(k) / T);
  // The crossings of the mean are those of the sine up to the small harmonic and the mean's
  // offset from -0.2 over 3.1 periods: 0.5 % of T.
  EXPECT_NEAR(history_period(t, u), T, 5e-3 * T);
  EXPECT_TRUE(std::isnan(history_period(t.head(10), u.head(10))));
}

mesh::Problem loaded(const mesh::Resolution& r) {
  mesh::Problem p = modal_cantilever(r, 1000, 0.3);
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  return p;
}

TEST(TransientStudy, RegistryRunsConserveEnergyAndRefuseWhatTheyCannotDo) {
  const mesh::Problem p = loaded({8, 2, 2});
  models::TransientRequest q;
  q.integrator = mss::Integrator::newmark;
  q.dt = 1e-3;
  q.duration = 0.2;
  q.nodes = {p.mesh.num_nodes() - 1};
  for (const std::string m : {"baudet", "springs-volume", "mss-mc"}) {
    const models::TransientRun r = registry::model_registry().transient(m, p, {}, q);
    ASSERT_EQ(r.time.size(), 201);
    // Newmark on the linearised model: the total energy is an invariant (round-off).
    EXPECT_LT((r.energy.array() - r.energy(0)).abs().maxCoeff(), 1e-10 * r.strain.maxCoeff()) << m;
    EXPECT_LT(r.u.col(1).minCoeff(), 0.0) << m;  // it falls under gravity
  }
  q.mass = models::MassKind::consistent;
  const models::TransientRun q2 = registry::model_registry().transient("fem-q2", p, {}, q);
  EXPECT_LT((q2.energy.array() - q2.energy(0)).abs().maxCoeff(), 1e-10 * q2.strain.maxCoeff());
  q.integrator = mss::Integrator::velocity_verlet;
  EXPECT_THROW(registry::model_registry().transient("fem-q1", p, {}, q), InputError);  // consistent + explicit
  EXPECT_THROW(registry::model_registry().transient("baudet", p, {}, q), InputError);  // no consistent mass
  q.mass = models::MassKind::lumped;
  q.duration = 0;
  EXPECT_THROW(registry::model_registry().transient("baudet", p, {}, q), InputError);
}

TEST(TransientStudy, QuickRun) {
  CommonOptions o;
  o.quick = true;
  o.out = (std::filesystem::temp_directory_path() / "mssfem_transient_quick").string();
  std::filesystem::remove_all(o.out);
  o.models = {"mss-mc", "fem-q1i", "fem-q1"};
  run_transient(o);
  for (const char* f : {"transient.csv", "transient.md", "transient.json", "transient_reference.csv",
                        "transient_mss-mc_8x2x2_newmark.csv", "transient_fem-q1-consistent_8x2x2_newmark.csv"})
    EXPECT_TRUE(std::filesystem::exists(o.out + "/" + f)) << f;
  std::ifstream in(o.out + "/transient.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_TRUE(j["reference"]["converged"].get<bool>());
  std::map<std::string, double> max_error, amplitude;
  for (const auto& run : j["runs"]) {
    if (!run.contains("max_error")) {  // only the consistent mass the mss integrators lack
      EXPECT_EQ(run["mass"], "consistent") << run.dump();
      EXPECT_NE(run["note"].get<std::string>().find("lumped masses only"), std::string::npos);
      continue;
    }
    const std::string key = run["model"].get<std::string>() + " " + run["mass"].get<std::string>() +
                            " " + run["resolution"].get<std::string>() + " " +
                            run["integrator"].get<std::string>();
    max_error[key] = run["max_error"];
    amplitude[key] = run["amplitude_error"];
    if (run["integrator"] == "newmark") {
      EXPECT_LT(run["energy_drift"].get<double>(), 1e-10) << key;
    }
    if (run["integrator"] == "implicit_euler") {
      EXPECT_GT(run["energy_drift"].get<double>(), 1e-3) << key;
    }
  }
  // mss-mc's rest tangent is exactly fem-q1i's and the lumped masses are the same.
  for (const char* integ : {"velocity_verlet", "newmark", "implicit_euler"})
    EXPECT_NEAR(max_error["mss-mc lumped 8x2x2 " + std::string(integ)],
                max_error["fem-q1i lumped 8x2x2 " + std::string(integ)], 1e-9)
        << integ;
  // Implicit Euler's numerical damping lowers the amplitude below Newmark's.
  EXPECT_LT(amplitude["fem-q1i lumped 8x2x2 implicit_euler"], amplitude["fem-q1i lumped 8x2x2 newmark"]);
  std::filesystem::remove_all(o.out);
}

}  // namespace
}  // namespace mssfem::experiments
