// brick_testvectors.json (model.md section 7): stiffnesses, c_ij, spring and corrective forces
// per corner for a deformed cube (nu = 0.3) and a 1 x 1.5 x 2 box (nu = 0.45), to 1e-10 relative.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {
namespace {

nlohmann::json load_vectors() {
  std::ifstream in(std::string(MSSFEM_SHARED_DOCS_DIR) + "/brick_testvectors.json");
  EXPECT_TRUE(in.good()) << "brick_testvectors.json not found";
  return nlohmann::json::parse(in);
}

Eigen::MatrixX3d rows3(const nlohmann::json& a) {
  Eigen::MatrixX3d m(static_cast<Eigen::Index>(a.size()), 3);
  for (size_t r = 0; r < a.size(); ++r)
    for (int c = 0; c < 3; ++c)
      m(static_cast<Eigen::Index>(r), c) = a[r][static_cast<size_t>(c)].get<double>();
  return m;
}

mesh::HexMesh one_brick(const Eigen::MatrixX3d& corners_rest, const Eigen::Vector3d& L) {
  mesh::HexMesh m;
  m.nodes = corners_rest;
  m.bricks.resize(1, 8);
  for (int a = 0; a < 8; ++a) m.bricks(0, a) = a;
  m.sizes = L.transpose();
  return m;
}

// Relative error against the largest entry of the reference (forces have entries near zero).
double rel(const Eigen::MatrixXd& got, const Eigen::MatrixXd& ref) {
  return (got - ref).cwiseAbs().maxCoeff() / ref.cwiseAbs().maxCoeff();
}

constexpr double kTol = 1e-10;  // the port reproduces the reference computation in double

TEST(BrickTestVectors, StiffnessesAndCoefficients) {
  const auto vec = load_vectors();
  ASSERT_EQ(vec.size(), 2u);
  for (const auto& e : vec) {
    const Eigen::Vector3d L(e["L"][0].get<double>(), e["L"][1].get<double>(),
                            e["L"][2].get<double>());
    const double E = e["E"].get<double>(), nu = e["nu"].get<double>();
    const BrickStiffness s = baudet_brick_stiffness(L, E, nu);
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(s.k_edge(i), e["k_edges"][static_cast<size_t>(i)].get<double>(),
                  kTol * std::abs(e["k_edges"][static_cast<size_t>(i)].get<double>()));
    EXPECT_NEAR(s.k_diag, e["kd"].get<double>(), kTol * e["kd"].get<double>());
    const Eigen::Matrix3d c = corrective_coefficients(L, nu);
    const Eigen::Matrix3d cref = rows3(e["c"]);
    EXPECT_LT(rel(c, cref), kTol) << c;
  }
}

TEST(BrickTestVectors, SpringAndCorrectiveForcesPerCorner) {
  const auto vec = load_vectors();
  for (const auto& e : vec) {
    const Eigen::Vector3d L(e["L"][0].get<double>(), e["L"][1].get<double>(),
                            e["L"][2].get<double>());
    const mesh::HexMesh m = one_brick(rows3(e["corners_rest"]), L);
    const Eigen::VectorXd x = flatten(rows3(e["corners"]));
    const mesh::Material mat{e["E"].get<double>(), e["nu"].get<double>(), 0.0};
    for (const char* rule : {"deformation", "trace"}) {
      ModelOptions mo;
      mo.rule = parse_corrective_rule(rule);
      auto model = make_model(m, mat, mo);
      const Eigen::MatrixX3d fs = unflatten(model->spring_forces(x));
      EXPECT_LT(rel(fs, rows3(e["spring_force"])), kTol) << rule;
      const Eigen::MatrixX3d fc = unflatten(model->corrective_forces(x));
      const Eigen::MatrixX3d fcref = rows3(e[std::string("corrective_") + rule]);
      EXPECT_LT(rel(fc, fcref), kTol) << rule << "\n" << fc << "\nref\n" << fcref;
      // total = spring_force + corrective_<rule> (the note in the file)
      EXPECT_LT(rel(unflatten(model->forces(x)), rows3(e["spring_force"]) + fcref), kTol);
    }
  }
}

}  // namespace
}  // namespace mssfem::mss
