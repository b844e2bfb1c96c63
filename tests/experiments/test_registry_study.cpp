// A model added to the registry at run time is listed by `mssfem models` and runs a study with
// no other change: the study loops over registered models and never branches on a name.
#include <gtest/gtest.h>

#include "mssfem/models/baudet_options.hpp"
#include "mssfem/registry/model_list.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/drivers/studies.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"
#include "test_util.hpp"

using namespace mssfem;
using namespace mssfem::experiments;

TEST(RegistryStudy, ModelRegisteredFromATestIsListedAndRunsAStudy) {
  // The test's model: Baudet's brick with the conservative `trace` rule whatever the study asks.
  models::ModelEntry e;
  e.name = "test-baudet-trace";
  e.description = "Baudet springs with the trace rule (registered by a test)";
  e.make = [](const mesh::Problem& p, const models::ModelSettings&) {
    mss::ModelOptions mo;
    mo.rule = mss::CorrectiveRule::trace;
    return std::unique_ptr<mss::ForceModel>(mss::make_model(p.mesh, p.material, mo));
  };
  if (!registry::model_registry().contains(e.name)) registry::model_registry().add(e);
  EXPECT_NE(registry::models_table().find("test-baudet-trace  Baudet springs with the trace rule"),
            std::string::npos)
      << registry::models_table();

  set_progress_quiet(true);
  CommonOptions o;
  o.out = test_util::fresh_dir("registry_study");
  o.quick = true;
  o.large_load = false;
  o.node_files = false;
  o.models = {"test-baudet-trace", "baudet"};
  o.model_settings.set(models::corrective_option(), mss::CorrectiveRule::trace);
  run_structural(cantilever_spec(o), o);
  const auto t = test_util::read_csv(o.out + "/cantilever.csv");
  // Both models at both quick resolutions; the test model equals Baudet with the trace rule
  // (same springs, same corrective forces, same solver): identical error columns.
  ASSERT_EQ(t.rows.size(), 4u);
  for (size_t r = 0; r < t.rows.size(); r += 2) {
    EXPECT_EQ(t.rows[r].at("model"), "test-baudet-trace");
    EXPECT_EQ(t.rows[r + 1].at("model"), "baudet");
    for (const char* c : {"mean_rel", "max_rel", "mean_nrm", "max_nrm"})
      EXPECT_EQ(t.rows[r].at(c), t.rows[r + 1].at(c)) << c;
  }
}

TEST(RegistryStudy, UnknownModelIsNamed) {
  CommonOptions o;
  o.out = test_util::fresh_dir("registry_unknown");
  o.quick = true;
  o.models = {"fem-q9"};
  try {
    run_structural(cantilever_spec(o), o);
    FAIL() << "unknown model accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("'fem-q9' is not a registered model"), std::string::npos)
        << e.what();
  }
}

TEST(RegistryStudy, EigenQ1BrickAgreesWithDealIIFemQ1) {
  // Two independent implementations of the same trilinear element on the same bricks, sets and
  // loads: the element-local Q1 of models/ (CHOLMOD) and the registered deal.II fem-q1 (UMFPACK
  // below 5000 DOFs). Both solve K u = f exactly, so they agree to round-off (cond(K) ~ 1e5).
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, {8, 2, 2}));
  p.material = {1000, 0.3, 1.0};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.sets["tip"] = mesh::faces_on_plane(p.mesh, 0, 0.4);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"tip", Eigen::Vector3d(0, 10, -20)});
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  auto q1 = models::make_brick_fem_model(p.mesh, p.material, models::BrickFormulation::q1);
  const Eigen::MatrixX3d u_eigen = models::solve_with_force_model(*q1, p, 1).u;
  const Eigen::MatrixX3d u_dealii = registry::model_registry().solve("fem-q1", p, {}, 1).u;
  const double scale = u_dealii.cwiseAbs().maxCoeff();
  EXPECT_GT(scale, 0.0);
  EXPECT_LT((u_eigen - u_dealii).cwiseAbs().maxCoeff(), 1e-9 * scale);
}
