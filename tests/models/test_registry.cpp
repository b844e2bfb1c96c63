// The model registry: names are unique, unknown names are named errors, and an entry with only
// a factory is solved by the generic static path exactly as mss::solve_static solves the model.
#include <gtest/gtest.h>

#include "../mss/mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/baudet_options.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {
ModelEntry baudet();
ModelEntry vangelder();
}  // namespace mssfem::models

using namespace mssfem;

TEST(Registry, NamesAreUniqueAndUnknownNamesAreNamed) {
  models::Registry r;
  r.add(models::baudet());
  r.add(models::vangelder());
  EXPECT_EQ(r.names(), (std::vector<std::string>{"baudet", "vangelder"}));
  EXPECT_THROW(r.add(models::baudet()), std::invalid_argument);
  models::ModelEntry empty;
  empty.name = "nothing";
  EXPECT_THROW(r.add(empty), std::invalid_argument);  // neither make nor solve
  try {
    r.at("fem-q9");
    FAIL() << "unknown model accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("fem-q9"), std::string::npos) << msg;
    EXPECT_NE(msg.find("baudet, vangelder"), std::string::npos) << msg;
  }
}

TEST(Registry, FactoryOnlyEntryIsSolvedLikeTheModel) {
  // A model added from outside the library (here: Van Gelder with 5 tetrahedra per brick under
  // another name) runs through the generic path; its displacements equal a direct call.
  models::Registry r;
  models::ModelEntry e;
  e.name = "vangelder-5";
  e.description = "test";
  e.make = [](const mesh::Problem& p, const models::ModelSettings&) {
    mss::ModelOptions mo;
    mo.kind = mss::ModelKind::vangelder;
    mo.tets_per_brick = 5;
    return std::unique_ptr<mss::ForceModel>(mss::make_model(p.mesh, p.material, mo));
  };
  r.add(e);
  const mesh::Problem p = mss::testing::cantilever(4, 1, 1, 0.5);
  const models::StaticRun run = r.solve("vangelder-5", p, {}, 1);
  mss::ModelOptions mo;
  mo.kind = mss::ModelKind::vangelder;
  mo.tets_per_brick = 5;
  const mss::StaticResult direct = mss::solve_static(p, mo);
  ASSERT_EQ(run.u.rows(), p.mesh.num_nodes());
  EXPECT_EQ((run.u - direct.displacements).cwiseAbs().maxCoeff(), 0.0);  // same calls, same bits
  EXPECT_GT(run.u.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(run.info.at("load_steps"), 1);
}

namespace {

/// The settings of the Baudet entry with a corrective rule, and the mss options they mean.
struct BaudetRule {
  models::ModelSettings settings;
  mss::ModelOptions options;
  explicit BaudetRule(mss::CorrectiveRule rule) {
    settings.set(models::corrective_option(), rule);
    options.rule = rule;
  }
};

models::Registry baudet_only() {
  models::Registry r;
  r.add(models::baudet());
  return r;
}

}  // namespace

TEST(Registry, BaudetEntryReadsTheCorrectiveRule) {
  const models::Registry r = baudet_only();
  const mesh::Problem p = mss::testing::cantilever(4, 1, 1, 0.5);
  const BaudetRule trace(mss::CorrectiveRule::trace);
  const Eigen::MatrixX3d u_def = r.solve("baudet", p, {}, 1).u;
  const Eigen::MatrixX3d u_trace = r.solve("baudet", p, trace.settings, 1).u;
  EXPECT_EQ((u_trace - mss::solve_static(p, trace.options).displacements).cwiseAbs().maxCoeff(),
            0.0);
  // The two rules are different models: on this cantilever they differ by far more than the
  // Newton tolerance (1e-10 of the load).
  EXPECT_GT((u_def - u_trace).cwiseAbs().maxCoeff(), 1e-6 * u_def.cwiseAbs().maxCoeff());
}

TEST(Registry, BaudetAppliedRuleCarriesTheProblemsLoadsInEveryUse) {
  // make, brick_model and solve of the entry build the same model as mss::make_model(problem):
  // rule `applied` with F_i from the problem's loads (model.md section 4), not zero.
  const models::Registry r = baudet_only();
  const mesh::Problem p = mss::testing::cantilever(4, 1, 1, 0.5);
  const BaudetRule applied(mss::CorrectiveRule::applied);
  const auto built = r.build("baudet", p, applied.settings);
  const Eigen::VectorXd x = built->rest_positions();
  const Eigen::VectorXd f = built->forces(x);
  EXPECT_EQ(f, mss::make_model(p, applied.options)->forces(x));
  EXPECT_GT(f.cwiseAbs().maxCoeff(), 0.0);  // the loaded bricks' corrective forces act at rest
  const mss::BrickModel bm = r.at("baudet").brick_model(p, p.mesh, applied.settings);
  ASSERT_TRUE(bm.corrective.has_value());
  EXPECT_GT(bm.corrective->applied.cwiseAbs().maxCoeff(), 0.0);
  const models::StaticRun run = r.solve("baudet", p, applied.settings, 2);
  mss::StaticOptions so;
  so.load_steps = 2;
  EXPECT_EQ(run.u, mss::solve_static(p, applied.options, so).displacements);  // same bits
}
