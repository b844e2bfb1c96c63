// The per-brick kernels: summed over the bricks they are the serial model's forces, tangent and
// energy for every spring model and corrective rule; brick_tangent is the derivative of
// brick_forces (central differences).
#include <gtest/gtest.h>

#include <random>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/brick_kernels.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

std::vector<ModelOptions> all_models() {
  std::vector<ModelOptions> c;
  for (CorrectiveRule r : {CorrectiveRule::deformation, CorrectiveRule::trace,
                           CorrectiveRule::applied, CorrectiveRule::none}) {
    ModelOptions o;
    o.rule = r;
    c.push_back(o);
  }
  for (int t : {5, 6}) {
    ModelOptions o;
    o.kind = ModelKind::vangelder;
    o.tets_per_brick = t;
    c.push_back(o);
  }
  return c;
}

std::string label(const ModelOptions& o) {
  return o.kind == ModelKind::vangelder ? "vangelder-" + std::to_string(o.tets_per_brick)
                                        : "baudet-" + to_string(o.rule);
}

struct Fixture {
  mesh::HexMesh mesh = block(3, 2, 2, Eigen::Vector3d(0.5, 0.3, 0.4));
  mesh::Material material{2e3, 0.32, 1.0};
  Eigen::VectorXd x;
  Fixture() {
    x = flatten(mesh.nodes);
    std::mt19937 gen(7);
    std::uniform_real_distribution<double> u(-0.04, 0.04);  // about 10 % of a brick
    for (Eigen::Index i = 0; i < x.size(); ++i) x(i) += u(gen);
  }
};

/// Given face forces for the `applied` rule (N), so that its corrective forces act.
void give_applied_forces(ModelOptions& o, const mesh::HexMesh& mesh) {
  if (o.rule == CorrectiveRule::applied)
    o.applied_face_forces.setConstant(mesh.num_bricks(), 3, 1.5);
}

TEST(BrickKernels, SummedOverBricksTheyAreTheSerialModel) {
  Fixture f;
  for (ModelOptions o : all_models()) {
    give_applied_forces(o, f.mesh);
    SCOPED_TRACE(label(o));
    const auto serial = make_model(f.mesh, f.material, o);
    const BrickModel bm = make_brick_model(f.mesh, f.material, o);
    Eigen::VectorXd force = Eigen::VectorXd::Zero(f.x.size());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(f.x.size(), f.x.size());
    double W = 0;
    for (int b = 0; b < bm.num_bricks(); ++b) {
      const ElementPositions xe = brick_positions(bm, b, f.x);
      const Eigen::Matrix<double, 3, 8> fb = brick_forces(bm, b, xe);
      const BrickTangent Kb = brick_tangent(bm, b, xe);
      W += brick_energy(bm, b, xe);
      for (int a = 0; a < 8; ++a) {
        force.segment<3>(3 * bm.corners(b, a)) += fb.col(a);
        for (int c = 0; c < 8; ++c)
          K.block<3, 3>(3 * bm.corners(b, a), 3 * bm.corners(b, c)) += Kb.block<3, 3>(3 * a, 3 * c);
      }
    }
    const Eigen::VectorXd fs = serial->forces(f.x);
    const Eigen::MatrixXd Ks = Eigen::MatrixXd(serial->tangent(f.x));
    // Round-off only: a merged spring sums its bricks' stiffness before multiplying.
    EXPECT_LE((force - fs).cwiseAbs().maxCoeff(), 1e-13 * fs.cwiseAbs().maxCoeff());
    EXPECT_LE((K - Ks).cwiseAbs().maxCoeff(), 1e-13 * Ks.cwiseAbs().maxCoeff());
    EXPECT_NEAR(W, serial->energy(f.x), 1e-13 * serial->energy(f.x));
  }
}

TEST(BrickKernels, TangentIsMinusTheDerivativeOfTheForces) {
  Fixture f;
  for (ModelOptions o : all_models()) {
    give_applied_forces(o, f.mesh);
    SCOPED_TRACE(label(o));
    const BrickModel bm = make_brick_model(f.mesh, f.material, o);
    const ElementPositions xe = brick_positions(bm, 4, f.x);
    const BrickTangent K = brick_tangent(bm, 4, xe);
    const double h = 1e-6;
    BrickTangent Kfd;
    for (int c = 0; c < 24; ++c) {
      ElementPositions xp = xe, xm = xe;
      xp(c % 3, c / 3) += h;
      xm(c % 3, c / 3) -= h;
      const Eigen::Matrix<double, 3, 8> d = brick_forces(bm, 4, xp) - brick_forces(bm, 4, xm);
      for (int r = 0; r < 24; ++r) Kfd(r, c) = -d(r % 3, r / 3) / (2 * h);
    }
    // Central differences: error ~ h^2 |f'''| ~ 1e-12 relative, plus round-off ~ eps |f| / h.
    EXPECT_LE((K - Kfd).cwiseAbs().maxCoeff(), 1e-7 * K.cwiseAbs().maxCoeff());
  }
}

TEST(BrickKernels, RefusesWhatTheSerialModelRefuses) {
  Fixture f;
  ModelOptions o;
  mesh::Material bad = f.material;
  bad.nu = 0.5;
  EXPECT_THROW(make_brick_model(f.mesh, bad, o), InputError);
  bad = f.material;
  bad.rho = -1;
  EXPECT_THROW(make_brick_model(f.mesh, bad, o), InputError);
  bad = f.material;
  bad.nu = -0.45;  // below eq. (10)'s limit for these bricks
  EXPECT_THROW(make_brick_model(f.mesh, bad, o), InputError);
}

TEST(BrickKernels, AppliedRuleCarriesTheProblemsLoadsInEveryFactory) {
  // model.md section 4, variant `applied`: F_i of each brick is the external load on its +i face
  // corners. Every factory from a problem sets them from the problem's consistent loads, the
  // per-brick form on a subset of the bricks too; a caller's F_i are kept.
  mesh::Problem p = testing::cantilever(3, 2, 2, 0.5);
  p.gravity = Eigen::Vector3d(0, -9.81, 0);  // loads on every brick, not only the tip
  ModelOptions o;
  o.rule = CorrectiveRule::applied;
  const Eigen::MatrixX3d F = applied_face_forces(p.mesh, mesh::consistent_nodal_loads(p));
  ASSERT_GT(F.col(1).cwiseAbs().minCoeff(), 0.0);  // gravity loads every brick's +y corners
  ASSERT_GT(F.col(2).cwiseAbs().maxCoeff(), 0.0);  // the tip traction some +z corners
  EXPECT_EQ(with_problem_loads(p, p.mesh, o).applied_face_forces, F);
  const auto serial = make_model(p, o);
  ASSERT_TRUE(serial->corrective());
  EXPECT_EQ(serial->corrective()->applied, F);
  const BrickModel whole = make_brick_model(p, p.mesh, o);
  EXPECT_EQ(whole.corrective->applied, F);
  // A subset of the bricks over all the nodes: the subset's own rows of F.
  mesh::HexMesh half = p.mesh;
  half.bricks = p.mesh.bricks.topRows(6);
  half.sizes = p.mesh.sizes.topRows(6);
  half.ijk = p.mesh.ijk.topRows(6);
  EXPECT_EQ(make_brick_model(p, half, o).corrective->applied, F.topRows(6));
  // solve_static(Problem) solves that model under the same loads, to the last bit.
  const StaticResult direct = solve_static(
      *make_model(p, o), flatten(mesh::consistent_nodal_loads(p)), mesh::dirichlet_dofs(p));
  EXPECT_EQ(solve_static(p, o).displacements, direct.displacements);
  // Given F_i win; the other rules and Van Gelder carry none.
  ModelOptions given = o;
  given.applied_face_forces.setConstant(p.mesh.num_bricks(), 3, 1.5);
  EXPECT_EQ(make_model(p, given)->corrective()->applied, given.applied_face_forces);
  for (ModelOptions other : all_models()) {
    if (other.rule == CorrectiveRule::applied && other.kind == ModelKind::baudet) continue;
    EXPECT_EQ(with_problem_loads(p, p.mesh, other).applied_face_forces.size(), 0) << label(other);
  }
  // The material is checked before the loads are read (make_model's errors first).
  mesh::Problem bad = p;
  bad.material.nu = 0.5;
  EXPECT_THROW(make_model(bad, o), InputError);
}

}  // namespace
}  // namespace mssfem::mss
