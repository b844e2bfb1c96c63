// Forces, energy and tangent: rigid-motion invariance, finite-difference checks (including the
// corrective part), spring merging, Van Gelder tetrahedra, deterministic parallel forces and
// the fused explicit step, the parallel tangent assembly.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Geometry>
#include <limits>
#include <random>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/lattice/explicit_stepper.hpp"

namespace mssfem::mss {
namespace {

using testing::block;

struct Case {
  const char* name;
  ModelOptions opt;
};

std::vector<Case> cases() {
  std::vector<Case> c;
  for (CorrectiveRule r :
       {CorrectiveRule::deformation, CorrectiveRule::trace, CorrectiveRule::none}) {
    ModelOptions o;
    o.rule = r;
    c.push_back({"baudet", o});
  }
  for (int t : {5, 6}) {
    ModelOptions o;
    o.kind = ModelKind::vangelder;
    o.tets_per_brick = t;
    c.push_back({"vangelder", o});
  }
  return c;
}

Eigen::VectorXd perturbed(const Eigen::VectorXd& x, double amp, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(-amp, amp);
  Eigen::VectorXd y = x;
  for (Eigen::Index i = 0; i < y.size(); ++i) y(i) += u(gen);
  return y;
}

TEST(Forces, RigidTranslationAndRotationGiveZeroForce) {
  const auto m = block(2, 1, 2, Eigen::Vector3d(1, 1.5, 1.2));
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.3, -2.0, 5.0);
  for (const auto& c : cases()) {
    auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0}, c.opt);
    Eigen::VectorXd x = model->rest_positions();
    for (int n = 0; n < m.num_nodes(); ++n) x.segment<3>(3 * n) = R * x.segment<3>(3 * n) + t;
    // Scale: the largest spring force k L0 at 100 % strain; zero means round-off of it.
    const double scale =
        model->springs().k.cwiseAbs().maxCoeff() * model->springs().rest_length.maxCoeff();
    EXPECT_LT(model->forces(x).cwiseAbs().maxCoeff(), 1e-12 * scale)
        << c.name << " " << to_string(c.opt.rule);
    EXPECT_LT(model->energy(x), 1e-24 * scale * model->springs().rest_length.maxCoeff());
  }
}

TEST(Forces, EnergyGradientMatchesCentralDifferences) {
  const auto m = block(2, 2, 1, Eigen::Vector3d(1, 1.5, 1.2));
  for (const auto& c : cases()) {
    auto model = make_model(m, mesh::Material{1000.0, 0.3, 0.0}, c.opt);
    const Eigen::VectorXd x = perturbed(model->rest_positions(), 0.1, 7);
    const Eigen::VectorXd g = model->energy_gradient(x);
    // Central differences: truncation O(h^2 W''') ~ 1e-12 k, round-off eps W / h ~ 1e-10 k.
    const double h = 1e-6;
    Eigen::VectorXd fd(x.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      fd(i) = (model->energy(xp) - model->energy(xm)) / (2 * h);
    }
    EXPECT_LT((g - fd).cwiseAbs().maxCoeff(), 1e-6 * g.cwiseAbs().maxCoeff()) << c.name;
    if (c.opt.rule == CorrectiveRule::none || c.opt.kind == ModelKind::vangelder) {
      EXPECT_LT((g + model->forces(x)).cwiseAbs().maxCoeff(), 1e-12 * g.cwiseAbs().maxCoeff());
    }
  }
}

TEST(Forces, TangentMatchesCentralDifferencesOfForces) {
  const auto m = block(2, 1, 2, Eigen::Vector3d(1, 1.5, 1.2));
  for (const auto& c : cases()) {
    auto model = make_model(m, mesh::Material{1000.0, 0.3, 0.0}, c.opt);
    const Eigen::VectorXd x = perturbed(model->rest_positions(), 0.1, 11);
    const Eigen::MatrixXd K = Eigen::MatrixXd(model->tangent(x));
    const double h = 1e-6;
    Eigen::MatrixXd fd(x.size(), x.size());
    for (Eigen::Index i = 0; i < x.size(); ++i) {
      Eigen::VectorXd xp = x, xm = x;
      xp(i) += h;
      xm(i) -= h;
      fd.col(i) = -(model->forces(xp) - model->forces(xm)) / (2 * h);  // K = -df/dx
    }
    EXPECT_LT((K - fd).cwiseAbs().maxCoeff(), 1e-6 * K.cwiseAbs().maxCoeff())
        << c.name << " " << to_string(c.opt.rule);
    const double asym = (K - K.transpose()).cwiseAbs().maxCoeff() / K.cwiseAbs().maxCoeff();
    if (model->symmetric_tangent()) {
      EXPECT_LT(asym, 1e-12) << to_string(c.opt.rule);
    } else {
      EXPECT_GT(asym, 1e-6) << "deformation rule tangent should be unsymmetric";
    }
    // energy_hessian is the spring part: equals the tangent without corrective forces.
    const Eigen::MatrixXd H = Eigen::MatrixXd(model->energy_hessian(x));
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
  }
}

TEST(Forces, TwoDimensionalTangentMatchesForces) {
  const RectMesh rm = rect_grid(2.0, 1.2, 2, 1);
  auto model =
      make_baudet_model_2d(rm, mesh::Material{1000.0, 0.2, 0.0}, CorrectiveRule::deformation);
  Eigen::VectorXd x = perturbed(model->rest_positions(), 0.05, 3);
  for (int n = 0; n < rm.num_nodes(); ++n) x(3 * n + 2) = 0;
  const Eigen::MatrixXd K = Eigen::MatrixXd(model->tangent(x));
  const double h = 1e-6;
  double err = 0;
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    if (i % 3 == 2) continue;
    Eigen::VectorXd xp = x, xm = x;
    xp(i) += h;
    xm(i) -= h;
    const Eigen::VectorXd col = -(model->forces(xp) - model->forces(xm)) / (2 * h);
    err = std::max(err, (K.col(i) - col).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(err, 1e-6 * K.cwiseAbs().maxCoeff());
}

TEST(Springs, SharedSpringsMergeWithSummedStiffness) {
  const auto m = block(2, 2, 2, Eigen::Vector3d::Ones());
  const double E = 1000, nu = 0.3;
  const SpringSet s = baudet_springs(m, E, nu);
  // 3 axes x 3 x 3 x 2 grid edges + 8 bricks x 4 inner diagonals
  EXPECT_EQ(s.num_springs(), 54 + 32);
  const double k_edge = E * (4 * nu + 1) / (8 * (1 + nu));  // eq. (9), a = 1
  // The centre edge from (1,1,0) to (1,1,1) is shared by 4 bricks.
  int centre0 = -1, centre1 = -1;
  for (int n = 0; n < m.num_nodes(); ++n) {
    if ((m.nodes.row(n) - Eigen::RowVector3d(1, 1, 0)).norm() < 1e-12) centre0 = n;
    if ((m.nodes.row(n) - Eigen::RowVector3d(1, 1, 1)).norm() < 1e-12) centre1 = n;
  }
  bool found = false;
  for (int i = 0; i < s.num_springs(); ++i)
    if (s.nodes(i, 0) == std::min(centre0, centre1) &&
        s.nodes(i, 1) == std::max(centre0, centre1)) {
      EXPECT_NEAR(s.k(i), 4 * k_edge, 1e-12 * k_edge);
      found = true;
    }
  EXPECT_TRUE(found);
  // Total mass rho V with rho V0 / 8 per corner.
  const Eigen::VectorXd mass = lumped_masses(m, 2.5);
  EXPECT_NEAR(mass.sum(), 2.5 * 8, 1e-12);
  EXPECT_NEAR(mass.maxCoeff(), 2.5 / 8 * 8, 1e-12);  // the centre node touches 8 bricks
}

TEST(Springs, VanGelderTetrahedraCoverTheBrick) {
  const auto m = block(1, 1, 1, Eigen::Vector3d(1, 1.5, 2));
  for (int t : {5, 6}) {
    const SpringSet s = vangelder_springs_3d(m, 1000.0, 0.3, t);
    // sum_c k_c c^2 = E sum_T 6 V_T = 6 E V (each tetrahedron has 6 edges)
    double sum = 0;
    for (int i = 0; i < s.num_springs(); ++i) sum += s.k(i) * s.rest_length(i) * s.rest_length(i);
    EXPECT_NEAR(sum, 6 * 1000.0 * 3.0, 1e-9 * sum) << t;
    EXPECT_EQ(s.num_springs(), t == 6 ? 19 : 18) << t;  // 12 edges + 7 or 6 diagonals
  }
}

TEST(Forces, ParallelForcesAreBitwiseDeterministic) {
  const auto m = block(12, 12, 12, Eigen::Vector3d::Ones());  // 1728 bricks, > parallel threshold
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  const Eigen::VectorXd x = perturbed(model->rest_positions(), 0.05, 5);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::VectorXd f1 = model->forces(x);
  omp_set_num_threads(2);
  const Eigen::VectorXd f2 = model->forces(x);
  omp_set_num_threads(saved);
  EXPECT_EQ((f1 - f2).cwiseAbs().maxCoeff(), 0.0);
}

// Corrective forces are scattered by the fixed schedule of the tangent (node ranges, then the
// elements between two). 17,408 bricks: every phase is above the parallel threshold (2048
// items). 1 and 2 threads agree bit for bit, and the sum matches a serial element-by-element
// sum to round-off (each node sums at most 8 shares, in another order: 1e-12 of the largest
// share is ample).
TEST(Forces, ScheduledCorrectiveForcesMatchElementSumOnAnyThreadCount) {
  const auto m = block(34, 16, 32, Eigen::Vector3d(0.8, 1.0, 0.9));
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  ASSERT_TRUE(model->corrective().has_value());
  const CorrectiveSet& cs = *model->corrective();
  const Eigen::VectorXd x = perturbed(model->rest_positions(), 0.05, 11);
  Eigen::VectorXd ref = Eigen::VectorXd::Zero(x.size());
  double share = 0;
  for (int e = 0; e < cs.num_elements(); ++e) {
    const Eigen::Matrix<double, 3, 8> fe = element_corrective_forces(cs, e, x, 1.0);
    share = std::max(share, fe.cwiseAbs().maxCoeff());
    for (int a = 0; a < 8; ++a) ref.segment<3>(3 * cs.corners(e, a)) += fe.col(a);
  }
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::VectorXd f1 = model->corrective_forces(x);
  const Eigen::VectorXd all1 = model->forces(x);
  omp_set_num_threads(2);
  const Eigen::VectorXd f2 = model->corrective_forces(x);
  const Eigen::VectorXd all2 = model->forces(x);
  omp_set_num_threads(saved);
  EXPECT_EQ((f1 - f2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((all1 - all2).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(share, 0.0);
  EXPECT_LE((f2 - ref).cwiseAbs().maxCoeff(), 1e-12 * share);
  const Eigen::VectorXd springs = model->spring_forces(x);
  EXPECT_LE((all2 - springs - f2).cwiseAbs().maxCoeff(),
            1e-12 * (share + springs.cwiseAbs().maxCoeff()));
}

// A collapsed brick inside a parallel loop (forces and tangent on 2 threads) is a SolverError,
// not a crash: with every node at the origin all bricks collapse, and the error names the lowest
// failing brick of the first phase, here brick 0 (its corners lie in the first node range).
TEST(Forces, CollapsedBrickInParallelLoopsIsASolverError) {
  const auto m = block(24, 20, 16, Eigen::Vector3d::Ones());
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  const Eigen::VectorXd x = Eigen::VectorXd::Zero(model->num_dofs());
  const int saved = omp_get_max_threads();
  omp_set_num_threads(2);
  for (int which = 0; which < 2; ++which) {
    try {
      if (which == 0) {
        (void)model->corrective_forces(x);
      } else {
        (void)model->tangent(x);
      }
      ADD_FAILURE() << (which == 0 ? "forces" : "tangent") << ": no error";
    } catch (const SolverError& e) {
      EXPECT_NE(std::string(e.what()).find("element 0 has collapsed"), std::string::npos)
          << e.what();
    }
  }
  omp_set_num_threads(saved);
}

// The scheduled parallel scatter of the tangent (node ranges, then the items between two):
// a mesh whose phases are above the parallel threshold (2048 items), assembled on 1 and 2
// threads (bitwise equal: one fixed order per entry), against a matrix-free product with each
// spring's and brick's block (round-off), and refilled in place by tangent_into at another state.
TEST(Forces, ParallelTangentMatchesBlockwiseProductOnAnyThreadCount) {
  const auto m = block(34, 16, 32, Eigen::Vector3d(0.8, 1.0, 0.9));  // 17,408 bricks
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  const Eigen::VectorXd x = perturbed(model->rest_positions(), 0.05, 3);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const SparseMatrix K1 = model->tangent(x);
  omp_set_num_threads(2);
  const SparseMatrix K2 = model->tangent(x);
  omp_set_num_threads(saved);
  ASSERT_EQ(K1.nonZeros(), K2.nonZeros());
  EXPECT_TRUE(
      std::equal(K1.innerIndexPtr(), K1.innerIndexPtr() + K1.nonZeros(), K2.innerIndexPtr()));
  EXPECT_EQ((Eigen::Map<const Eigen::VectorXd>(K1.valuePtr(), K1.nonZeros()) -
             Eigen::Map<const Eigen::VectorXd>(K2.valuePtr(), K2.nonZeros()))
                .cwiseAbs()
                .maxCoeff(),
            0.0);
  const Eigen::VectorXd v = perturbed(Eigen::VectorXd::Zero(x.size()), 1.0, 4);
  Eigen::VectorXd ref = Eigen::VectorXd::Zero(x.size());
  const SpringSet& s = model->springs();
  for (int i = 0; i < s.num_springs(); ++i) {
    const int p = s.nodes(i, 0), q = s.nodes(i, 1);
    const Eigen::Vector3d d = x.segment<3>(3 * q) - x.segment<3>(3 * p);
    const double l = d.norm();
    const Eigen::Matrix3d P = d * d.transpose() / (l * l);
    const Eigen::Matrix3d Ks =
        s.k(i) * (P + (1 - s.rest_length(i) / l) * (Eigen::Matrix3d::Identity() - P));
    const Eigen::Vector3d kv = Ks * (v.segment<3>(3 * p) - v.segment<3>(3 * q));
    ref.segment<3>(3 * p) += kv;
    ref.segment<3>(3 * q) -= kv;
  }
  const CorrectiveSet& cs = *model->corrective();
  for (int e = 0; e < cs.num_elements(); ++e) {
    Eigen::Matrix<double, 24, 1> ve;
    for (int a = 0; a < 8; ++a) ve.segment<3>(3 * a) = v.segment<3>(3 * cs.corners(e, a));
    const Eigen::Matrix<double, 24, 1> je = element_corrective_jacobian(cs, e, x, 1.0) * ve;
    for (int a = 0; a < 8; ++a) ref.segment<3>(3 * cs.corners(e, a)) -= je.segment<3>(3 * a);
  }
  const Eigen::VectorXd Kv = K2 * v;
  EXPECT_LT((Kv - ref).cwiseAbs().maxCoeff(), 1e-12 * ref.cwiseAbs().maxCoeff());
  SparseMatrix K = K2;  // refilled at another state, and from an empty matrix
  const Eigen::VectorXd y = perturbed(model->rest_positions(), 0.05, 9);
  model->tangent_into(y, K);
  SparseMatrix E;
  model->tangent_into(y, E);
  const SparseMatrix Ky = model->tangent(y);
  for (const SparseMatrix* A : {&K, &E}) {
    ASSERT_EQ(A->nonZeros(), Ky.nonZeros());
    EXPECT_EQ((Eigen::Map<const Eigen::VectorXd>(A->valuePtr(), A->nonZeros()) -
               Eigen::Map<const Eigen::VectorXd>(Ky.valuePtr(), Ky.nonZeros()))
                  .cwiseAbs()
                  .maxCoeff(),
              0.0);
  }
  EXPECT_GT((K2 * v - Ky * v).norm(), 1e-6 * Kv.norm());  // the two states differ
}

/// n steps of symplectic Euler done as forces(x), then v += dt minv (f + f_ext), x += dt v.
void reference_steps(const MassSpringModel& model, Eigen::VectorXd& x, Eigen::VectorXd& v,
                     double dt, const Eigen::VectorXd& minv, const Eigen::VectorXd& fe, int n) {
  for (int s = 0; s < n; ++s) {
    v += dt * minv.cwiseProduct(model.forces(x) + fe);
    x += dt * v;
  }
}

/// Three explicit steps by `steps(x, v, dt, minv, f_ext)` (in place) from a random state under
/// random loads, every fifth DOF fixed (minv = 0) and at rest, against forces-then-update: equal
/// to round-off (1e-12 of the change: only each node's summation order differs), 1 and 2 threads
/// bitwise equal, the fixed DOFs keep x and v.
template <class Steps>
void expect_three_steps_match(const MassSpringModel& model, unsigned seed, Steps&& steps) {
  const int n = model.num_nodes();
  const Eigen::VectorXd x0 = perturbed(model.rest_positions(), 5e-4, seed);
  Eigen::VectorXd v0 = perturbed(Eigen::VectorXd::Zero(3 * n), 0.1, seed + 1);
  const Eigen::VectorXd fe = perturbed(Eigen::VectorXd::Zero(3 * n), 1e-3, seed + 2);
  Eigen::VectorXd minv = (perturbed(Eigen::VectorXd::Zero(3 * n), 1.0, seed + 3).array() + 2.0);
  for (int d = 0; d < 3 * n; d += 5) minv(d) = v0(d) = 0;
  const double dt = 1e-4;
  Eigen::VectorXd xr = x0, vr = v0;
  reference_steps(model, xr, vr, dt, minv, fe, 3);
  const int saved = omp_get_max_threads();
  Eigen::VectorXd xs[2], vs[2];
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    xs[t - 1] = x0;
    vs[t - 1] = v0;
    steps(xs[t - 1], vs[t - 1], dt, minv, fe);
  }
  omp_set_num_threads(saved);
  // x + dt v rounds to x's last bit: one ulp of |x| beside the change's round-off.
  const double ulp = std::numeric_limits<double>::epsilon() * xr.cwiseAbs().maxCoeff();
  EXPECT_LT((vs[0] - vr).cwiseAbs().maxCoeff(), 1e-12 * (vr - v0).cwiseAbs().maxCoeff());
  EXPECT_LE((xs[0] - xr).cwiseAbs().maxCoeff(), 1e-12 * (xr - x0).cwiseAbs().maxCoeff() + ulp);
  EXPECT_EQ((xs[0] - xs[1]).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((vs[0] - vs[1]).cwiseAbs().maxCoeff(), 0.0);
  for (int d = 0; d < 3 * n; d += 5) {
    EXPECT_EQ(vs[0](d), v0(d));
    EXPECT_EQ(xs[0](d), x0(d));
  }
}

// The fused springs-only step (the direction-major lattice sweep on a full box, the CSR sweep
// on an L-shape) against forces-then-update.
TEST(SymplecticEuler, FusedStepMatchesForcesThenUpdate) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  const mesh::HexMesh box = block(19, 19, 39, Eigen::Vector3d(0.01, 0.01, 0.01));  // 16000 nodes
  const mesh::HexMesh ell = mesh::build_hex_mesh(mesh::l_shape_grid(
      Eigen::Vector3d::Zero(), Eigen::Vector3d(0.4, 0.4, 0.4), 0.2, 0.2, {20, 20, 20}));
  ModelOptions springs_only;
  springs_only.rule = CorrectiveRule::none;
  for (const mesh::HexMesh* m : {&box, &ell}) {
    auto model = make_model(*m, mat, springs_only);
    // The lattice layout: 7 directions of k (8 B) + 144 B of node arrays per node.
    EXPECT_EQ(model->fused_step_bytes() == 200.0 * model->num_nodes(), m == &box);
    expect_three_steps_match(*model, 11,
                             [&](Eigen::VectorXd& x, Eigen::VectorXd& v, double dt,
                                 const Eigen::VectorXd& minv, const Eigen::VectorXd& fe) {
                               for (int s = 0; s < 3; ++s)
                                 model->symplectic_euler_step(x, v, dt, minv, fe);
                             });
  }
}

// The stepper's structure-of-arrays lattice path against forces-then-update: springs only and
// with the corrective forces of every rule on a box of 14,079 nodes (not a multiple of the
// 8-node chunk), on an L-shape (a lattice with holes: the box's other points) and on a box of
// unequal spacings; the flat fallback on a graded box (not a lattice).
TEST(ExplicitStepper, MatchesForcesThenUpdateOnEveryLayout) {
  const mesh::Material mat{1000.0, 0.3, 1.0};
  const mesh::HexMesh box = block(18, 18, 38, Eigen::Vector3d(0.01, 0.01, 0.01));
  const mesh::HexMesh ell = mesh::build_hex_mesh(mesh::l_shape_grid(
      Eigen::Vector3d::Zero(), Eigen::Vector3d(0.4, 0.4, 0.4), 0.2, 0.2, {12, 12, 12}));
  const mesh::HexMesh flat = block(11, 7, 5, Eigen::Vector3d(0.01, 0.012, 0.008));
  mesh::HexMesh graded = block(6, 5, 7, Eigen::Vector3d(0.01, 0.01, 0.01));
  for (int i = 0; i < graded.num_nodes(); ++i) graded.nodes(i, 0) *= 1 + 3 * graded.nodes(i, 0);
  for (int b = 0; b < graded.num_bricks(); ++b)
    for (int i = 0; i < 3; ++i)
      graded.sizes(b, i) =
          graded.nodes(graded.bricks(b, 1 << i), i) - graded.nodes(graded.bricks(b, 0), i);
  auto rule = [](CorrectiveRule r, const mesh::HexMesh* m = nullptr) {
    ModelOptions o;
    o.rule = r;
    if (m)
      o.applied_face_forces = perturbed(Eigen::VectorXd::Zero(3 * m->num_bricks()), 0.02, 5)
                                  .reshaped<Eigen::RowMajor>(m->num_bricks(), 3);
    return o;
  };
  struct Run {
    const mesh::HexMesh* mesh;
    ModelOptions opt;
    bool soa;
  };
  for (const Run& run : {Run{&box, rule(CorrectiveRule::none), true},
                         Run{&box, rule(CorrectiveRule::deformation), true},
                         Run{&box, rule(CorrectiveRule::trace), true},
                         Run{&box, rule(CorrectiveRule::applied, &box), true},
                         Run{&ell, rule(CorrectiveRule::none), true},
                         Run{&ell, rule(CorrectiveRule::deformation), true},
                         Run{&flat, rule(CorrectiveRule::deformation), true},
                         Run{&graded, rule(CorrectiveRule::deformation), false}}) {
    SCOPED_TRACE("rule " + to_string(run.opt.rule) + ", " + std::to_string(run.mesh->num_nodes()) +
                 " nodes");
    auto model = make_model(*run.mesh, mat, run.opt);
    expect_three_steps_match(*model, 21,
                             [&](Eigen::VectorXd& x, Eigen::VectorXd& v, double dt,
                                 const Eigen::VectorXd& minv, const Eigen::VectorXd& fe) {
                               ExplicitStepper stepper(*model, x, v, minv, fe);
                               EXPECT_EQ(stepper.structure_of_arrays(), run.soa);
                               stepper.step(dt, 2);
                               stepper.step(dt);
                               x = stepper.positions();
                               v = stepper.velocities();
                             });
  }
}

// The reporting step on a lattice large enough for its threaded passes (5,832 nodes, 23 blocks
// of 256 points): the energy W(x) and the forces at the requested DOFs before the update equal
// energy() and forces() at x to round-off, and 1 and 2 threads agree bit for bit (W, forces,
// state: one summation order for any thread count).
TEST(ExplicitStepper, ReportingStepIsThreadCountIndependent) {
  const mesh::HexMesh box = block(17, 17, 17, Eigen::Vector3d(0.01, 0.01, 0.01));
  ModelOptions o;
  o.rule = CorrectiveRule::deformation;
  auto model = make_model(box, mesh::Material{1000.0, 0.3, 1.0}, o);
  const int n = model->num_nodes();
  ASSERT_GE(n, 4096);
  const Eigen::VectorXd x0 = perturbed(model->rest_positions(), 0.05, 21);
  const Eigen::VectorXd v0 = perturbed(Eigen::VectorXd::Zero(3 * n), 1e-3, 22);
  const Eigen::VectorXd minv = Eigen::VectorXd::Constant(3 * n, 2.0);
  const Eigen::VectorXd fe = Eigen::VectorXd::Zero(3 * n);
  std::vector<int> dofs;
  for (int d = 0; d < 3 * n; d += 37) dofs.push_back(d);
  const int saved = omp_get_max_threads();
  double W[2];
  Eigen::VectorXd f[2], x[2], v[2];
  for (int t = 1; t <= 2; ++t) {
    omp_set_num_threads(t);
    ExplicitStepper s(*model, x0, v0, minv, fe);
    ASSERT_TRUE(s.structure_of_arrays());
    s.step_reporting(1e-4, dofs, f[t - 1], W[t - 1]);
    s.state(x[t - 1], v[t - 1]);
  }
  omp_set_num_threads(saved);
  const double W_ref = model->energy(x0);
  const Eigen::VectorXd F = model->forces(x0);
  EXPECT_GT(W_ref, 0.0);
  EXPECT_NEAR(W[0], W_ref, 1e-12 * W_ref);
  double fmax = 0, df = 0;
  for (size_t i = 0; i < dofs.size(); ++i) {
    fmax = std::max(fmax, std::abs(F(dofs[i])));
    df = std::max(df, std::abs(f[0](static_cast<Eigen::Index>(i)) - F(dofs[i])));
  }
  EXPECT_GT(fmax, 0.0);
  EXPECT_LT(df, 1e-12 * fmax);
  EXPECT_EQ(W[0], W[1]);
  EXPECT_EQ((f[0] - f[1]).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((x[0] - x[1]).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((v[0] - v[1]).cwiseAbs().maxCoeff(), 0.0);
}

TEST(ExplicitStepper, RefusesBadSizesMassesAndTimeSteps) {
  auto model =
      make_model(block(2, 2, 2, Eigen::Vector3d::Ones()), mesh::Material{1000.0, 0.3, 1.0});
  const Eigen::VectorXd x = model->rest_positions(), z = Eigen::VectorXd::Zero(x.size());
  const Eigen::VectorXd one = Eigen::VectorXd::Ones(x.size());
  EXPECT_THROW(ExplicitStepper(*model, x, z.head(3), one, z), InputError);
  Eigen::VectorXd bad = one;
  bad(4) = -1;
  EXPECT_THROW(ExplicitStepper(*model, x, z, bad, z), InputError);
  ExplicitStepper s(*model, x, z, one, z);
  EXPECT_THROW(s.step(0.0), InputError);
  EXPECT_THROW(s.step(std::nan("")), InputError);
}

}  // namespace
}  // namespace mssfem::mss
