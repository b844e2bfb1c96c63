// Zero-energy (twist) modes of model.md section 5 and the singular static solve.
#include <gtest/gtest.h>

#include <random>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/solvers/modes.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

std::vector<int> clamped_x0(const mesh::HexMesh& m) {
  std::vector<int> f;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (std::abs(m.nodes(n, 0)) < 1e-12)
      for (int c = 0; c < 3; ++c) f.push_back(3 * n + c);
  return f;
}

std::map<int, double> as_dirichlet(const std::vector<int>& f) {
  std::map<int, double> d;
  for (int i : f) d[i] = 0.0;
  return d;
}

TEST(ZeroEnergyModes, CountsMatchModelMd) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  for (CorrectiveRule r :
       {CorrectiveRule::deformation, CorrectiveRule::trace, CorrectiveRule::none}) {
    ModelOptions mo;
    mo.rule = r;
    {
      auto model = make_model(block(1, 1, 1, Eigen::Vector3d::Ones()), mat, mo);
      const ZeroModeReport rep = count_zero_energy_modes(*model, {});
      EXPECT_EQ(rep.rigid_modes, 6);
      EXPECT_EQ(rep.nullity, 9);
      EXPECT_EQ(rep.zero_energy_modes, 3) << to_string(r);
    }
    {
      const auto m = block(4, 1, 1, Eigen::Vector3d::Ones());
      auto model = make_model(m, mat, mo);
      const ZeroModeReport rep = count_zero_energy_modes(*model, clamped_x0(m));
      EXPECT_EQ(rep.rigid_modes, 0);
      EXPECT_EQ(rep.zero_energy_modes, 4) << to_string(r);
    }
    {
      const auto m = block(2, 2, 2, Eigen::Vector3d::Ones());
      auto model = make_model(m, mat, mo);
      const ZeroModeReport rep = count_zero_energy_modes(*model, clamped_x0(m));
      EXPECT_EQ(rep.zero_energy_modes, 0) << to_string(r);
      EXPECT_EQ(rep.nullity, 0);
    }
  }
  // Van Gelder tetrahedra are rigid: no mechanism in a one-brick-thick column (5 or 6 tets).
  for (int t : {5, 6}) {
    const auto m = block(4, 1, 1, Eigen::Vector3d::Ones());
    ModelOptions vg;
    vg.kind = ModelKind::vangelder;
    vg.tets_per_brick = t;
    auto model = make_model(m, mat, vg);
    EXPECT_EQ(count_zero_energy_modes(*model, clamped_x0(m)).nullity, 0) << t;
    EXPECT_EQ(count_zero_energy_modes(*model, {}).zero_energy_modes, 0) << t;
  }
  // A free box brick has the same 3 twist modes.
  auto box = make_model(block(1, 1, 1, Eigen::Vector3d(1, 1.5, 1.2)), mat);
  EXPECT_EQ(count_zero_energy_modes(*box, {}).zero_energy_modes, 3);
}

struct Column {
  mesh::HexMesh m = block(4, 1, 1, Eigen::Vector3d::Ones());
  std::unique_ptr<MassSpringModel> model = make_model(m, mesh::Material{1000.0, 0.3, 0.0});
  std::map<int, double> bc = as_dirichlet(clamped_x0(m));
  Eigen::VectorXd axial_load(double F) const {
    Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * m.num_nodes());
    for (int n = 0; n < m.num_nodes(); ++n)
      if (std::abs(m.nodes(n, 0) - 4) < 1e-12) f(3 * n) = F / 4;
    return f;
  }
};

TEST(SingularSolve, LoadOrthogonalToMechanismGivesMinimumNormEquilibrium) {
  Column c;
  const Eigen::VectorXd f = c.axial_load(1.0);  // strain ~1e-3
  StaticOptions so;
  so.load_steps = 2;
  const StaticResult r = solve_static(*c.model, f, c.bc, so);
  EXPECT_TRUE(r.singular);
  EXPECT_EQ(r.zero_energy_modes, 4);
  EXPECT_EQ(r.linear_solver, "pinv");
  // Equilibrium at the free DOFs to the solver tolerance.
  Eigen::VectorXd R = c.model->forces(r.x) + f;
  for (const auto& [d, v] : c.bc) R(d) = 0;
  EXPECT_LT(R.norm(), 1e-9 * f.norm());
  // No component along the mechanism (minimum norm); the symmetric load leaves them unexcited.
  const ZeroModeReport rep = count_zero_energy_modes(*c.model, clamped_x0(c.m));
  Eigen::VectorXd uf;
  {
    const Eigen::VectorXd u = r.x - c.model->rest_positions();
    std::vector<double> v;
    for (int d = 0; d < u.size(); ++d)
      if (!c.bc.count(d)) v.push_back(u(d));
    uf = Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  }
  EXPECT_LT((rep.right_null.transpose() * uf).norm(), 1e-8 * uf.norm());
  // Tip displacement close to F L / (E A) (clamped end: within a few per cent).
  const double tip = r.displacements.col(0).maxCoeff();
  EXPECT_NEAR(tip / (1.0 * 4 / 1000.0), 1.0, 0.1);
}

TEST(SingularSolve, LoadExcitingMechanismFailsWithCause) {
  Column c;
  std::mt19937 gen(1);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * c.m.num_nodes());
  for (Eigen::Index i = 0; i < f.size(); ++i) f(i) = u(gen);
  try {
    solve_static(*c.model, f, c.bc);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    const std::string w = e.what();
    EXPECT_NE(w.find("4 zero-energy"), std::string::npos) << w;
    EXPECT_NE(w.find("not orthogonal"), std::string::npos) << w;
  }
  StaticOptions so;
  so.singular = SingularPolicy::fail;
  try {
    solve_static(*c.model, c.axial_load(1.0), c.bc, so);
    FAIL() << "expected SolverError";
  } catch (const SolverError& e) {
    EXPECT_NE(std::string(e.what()).find("singular: 4 zero-energy"), std::string::npos) << e.what();
  }
}

// The assembled twist modes of an unconstrained M2 grid: u_x = (-1)^(j+k), u_y = (-1)^(i+k),
// u_z = (-1)^(i+j) keep every edge and inner diagonal at its rest length to first order, so the
// rest tangent (springs and corrective part) annihilates them; the AMG near-null space of the
// large static solves (solvers/src/ml_amg.cpp) is built on this. The other sign
// patterns, e.g. u_x = (-1)^j, stretch springs: a check that the test can fail.
TEST(ZeroEnergyModes, GridHourglassFieldsAreInTheRestTangentKernel) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  const Eigen::Vector3d h(1.0, 1.2, 1.4);  // brick sizes, m (eq. 10 edges stay positive)
  for (CorrectiveRule r : {CorrectiveRule::deformation, CorrectiveRule::none}) {
    ModelOptions mo;
    mo.rule = r;
    const mesh::HexMesh m = block(3, 4, 5, h);
    auto model = make_model(m, mat, mo);
    const SparseMatrix K = model->tangent(model->rest_positions());
    const double kmax = K.coeffs().cwiseAbs().maxCoeff();
    const auto field = [&](int comp, int flip_a, int flip_b) {
      Eigen::VectorXd u = Eigen::VectorXd::Zero(K.rows());
      for (int n = 0; n < m.num_nodes(); ++n) {
        int s = 0;
        for (int a : {flip_a, flip_b})
          if (a >= 0) s += static_cast<int>(std::lround(m.nodes(n, a) / h[a]));
        u[3 * n + comp] = (s % 2) ? -1.0 : 1.0;
      }
      return u;
    };
    for (int c = 0; c < 3; ++c) {
      const Eigen::VectorXd hg = field(c, (c + 1) % 3, (c + 2) % 3);
      EXPECT_LT((K * hg).norm(), 1e-12 * kmax * hg.norm()) << to_string(r) << " component " << c;
      const Eigen::VectorXd one_flip = field(c, (c + 1) % 3, -1);
      EXPECT_GT((K * one_flip).norm(), 1e-2 * kmax * one_flip.norm() / std::sqrt(K.rows()))
          << to_string(r) << " component " << c;
    }
  }
}

}  // namespace
}  // namespace mssfem::mss
