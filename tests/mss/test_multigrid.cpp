// The lattice multigrid V-cycle (mss/multigrid.hpp): its contraction as a stationary iteration
// on the MSS rest tangent (resolution-independent: the multigrid property), the hourglass
// branch, other lattices, the static solve through it, the unsymmetric tangent's own V-cycle,
// implicit dynamics through it, and its input errors.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/CholmodSupport>
#include <cmath>
#include <string>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/lattice/multigrid.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss {
namespace {

using testing::block;
using testing::cantilever;

/// K[free, free] (symmetric part) of the default model's rest tangent, clamped at x = 0.
struct Clamped {
  mesh::HexMesh m;
  std::vector<int> fixed;
  SparseMatrix S;
};
Clamped clamped(mesh::HexMesh m) {
  Clamped c;
  c.m = std::move(m);
  auto model = make_model(c.m, mesh::Material{1000.0, 0.3, 1.0});
  for (int n = 0; n < c.m.num_nodes(); ++n)
    if (c.m.nodes(n, 0) == 0.0)
      for (int a = 0; a < 3; ++a) c.fixed.push_back(3 * n + a);
  const ReducedSystem rs(model->num_dofs(), c.fixed);
  c.S = symmetric_part(rs.extract_ff(model->tangent(model->rest_positions())));
  return c;
}

/// Stationary iteration y += B (b - S y), B one V-cycle, for b = 1: the mean residual
/// reduction per cycle over cycles 6 to 12 (past the start-up), and y in *y.
double contraction(const Clamped& c, const MultigridOptions& o, Eigen::VectorXd* y = nullptr,
                   int cycles = 12) {
  auto mg = make_lattice_multigrid(c.m.nodes, c.fixed, o);
  mg->factor(c.S);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(c.S.rows());
  Eigen::VectorXd x = Eigen::VectorXd::Zero(b.size()), r = b;
  double r6 = 0, r12 = 0;
  for (int k = 1; k <= cycles; ++k) {
    x += mg->solve(r);
    r = b - c.S * x;
    if (k == 6) r6 = r.norm();
    if (k == 12) r12 = r.norm();
  }
  if (y) *y = x;
  return std::pow(r12 / r6, 1.0 / 6);
}

// Multigrid's defining property: a fixed contraction per cycle as h halves. Measured with the
// defaults: 0.18 (32x8x8, 7.8k DOFs) and 0.21 (64x16x16, 54k DOFs); 0.3 leaves a margin for the
// start vector and the platform.
TEST(Multigrid, VCycleContractsIndependentlyOfResolution) {
  const Eigen::Vector3d h = Eigen::Vector3d::Constant(0.0125);
  const Clamped coarse = clamped(block(32, 8, 8, h));
  const Clamped fine = clamped(block(64, 16, 16, h));
  Eigen::VectorXd y;
  const double rc = contraction(coarse, {}, &y, 20);
  const double rf = contraction(fine, {});
  EXPECT_LT(rc, 0.3);
  EXPECT_LT(rf, 0.3);
  EXPECT_LT(std::abs(rf - rc), 0.1);
  // 20 cycles at <= 0.3 each: the CHOLMOD solution to round-off times the condition number.
  const Eigen::CholmodSupernodalLLT<SparseMatrix> chol(coarse.S);
  const Eigen::VectorXd ref = chol.solve(Eigen::VectorXd::Ones(coarse.S.rows()));
  EXPECT_LT((y - ref).norm(), 1e-8 * ref.norm());
}

// The grid's hourglass fields with a smooth envelope are the clamped tangent's lowest modes
// (model.md section 5); no trilinear coarse space holds them. Without the branch the cycle
// barely contracts (measured 0.97 at 32x8x8) and gets no better with more cycles.
TEST(Multigrid, HourglassBranchCarriesTheEnvelopeModes) {
  const Clamped c = clamped(block(32, 8, 8, Eigen::Vector3d::Constant(0.0125)));
  MultigridOptions without;
  without.hourglass_branch = false;
  EXPECT_GT(contraction(c, without), 0.8);
  EXPECT_LT(contraction(c, {}), 0.3);
}

// Unequal spacings per axis, counts that are not powers of two (odd coarse intervals), and
// lattices with missing nodes (an L-shape whose notch lies on an even or an odd plane, where
// the interpolation is renormalised over the coarse nodes present). Measured 0.18 to 0.28.
TEST(Multigrid, ContractsOnOtherLattices) {
  const std::vector<std::pair<std::string, mesh::HexMesh>> meshes = {
      {"bricks 1.4 x 1 x 0.9", block(16, 8, 8, Eigen::Vector3d(0.014, 0.01, 0.009))},
      {"33 x 9 x 7", block(33, 9, 7, Eigen::Vector3d::Constant(0.01))},
      {"L, notch on plane 8",
       mesh::build_hex_mesh(mesh::l_shape_grid({0, 0, 0}, {4, 4, 1}, 2, 2, {16, 16, 4}))},
      {"L, notch on plane 11",
       mesh::build_hex_mesh(mesh::l_shape_grid({0, 0, 0}, {5, 5, 1}, 3, 3, {20, 20, 4}))}};
  for (const auto& [name, m] : meshes) EXPECT_LT(contraction(clamped(m), {}), 0.35) << name;
}

// Products on all threads sum each entry in one order, so the cycle does not depend on the
// thread count (up to the coarsest CHOLMOD solve's BLAS).
TEST(Multigrid, CycleDoesNotDependOnTheThreadCount) {
  const Clamped c = clamped(block(32, 8, 8, Eigen::Vector3d::Constant(0.0125)));
  const int threads = omp_get_max_threads();
  Eigen::VectorXd y[2];
  for (int t : {1, 2}) {
    omp_set_num_threads(t);
    contraction(c, {}, &y[t - 1]);
  }
  omp_set_num_threads(threads);
  EXPECT_LE((y[0] - y[1]).norm(), 1e-13 * y[0].norm());
}

// The same equilibrium as the CHOLMOD path: both stop at |r| <= 1e-10 |load|, so the
// displacements agree to about that times the condition number of the tangent.
TEST(Multigrid, StaticSolveMatchesTheDirectSolver) {
  const mesh::Problem p = cantilever(32, 8, 8, 40.0);  // tip deflection ~2 % of the length
  StaticOptions mg;
  mg.linear = kLinearSolvers.parse("multigrid");
  ASSERT_EQ(mg.linear, LinearSolver::multigrid);
  mg.gmres_forcing_start = 1e-2;
  const StaticResult a = solve_static(p, {}, mg);
  StaticOptions direct;
  direct.linear = LinearSolver::symmetrized;
  const StaticResult d = solve_static(p, {}, direct);
  EXPECT_EQ(a.linear_solver, "lattice-mg-gmres");
  EXPECT_NE(d.linear_solver, a.linear_solver);
  const double umax = d.displacements.cwiseAbs().maxCoeff();
  EXPECT_GT(umax, 0.01 * 32);
  EXPECT_LT((a.displacements - d.displacements).cwiseAbs().maxCoeff(), 1e-7 * umax);
  int newton = 0;
  for (int i : a.iterations) newton += i;
  EXPECT_EQ(a.factorizations, newton);  // the tangent's hierarchy, rebuilt at every iteration
}

/// A cube of N^3 unit bricks clamped at its base, with a shear traction of resultant `shear`
/// (N, along x) on its top.
mesh::Problem sheared_cube(int N, double shear) {
  mesh::Problem p;
  p.mesh = block(N, N, N, Eigen::Vector3d::Constant(1.0 / N));
  p.material = {1000.0, 0.3, 0.0};
  p.sets["base"] = mesh::faces_on_plane(p.mesh, 2, 0.0);
  p.sets["top"] = mesh::faces_on_plane(p.mesh, 2, 1.0);
  p.dirichlet.push_back({"base", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"top", mesh::traction_for_resultant(p, "top", {shear, 0, 0})});
  return p;
}

// The `deformation` rule's unsymmetric part acts on smooth fields, so a V-cycle of the
// symmetric part leaves GMRES long once the cube is deformed, and a V-cycle built from the
// tangent itself does not. Measured on the 12^3 cube at 15 % shear displacement: 76 GMRES
// iterations plus V-cycles in 6 Newton steps, against 312 in 9 with the rest tangent's V-cycle
// kept (the deformed tangent's symmetric part is indefinite here: a V-cycle of it fails at the
// coarsest CHOLMOD factor); the bound 140 and the factor 2 leave room for the platform.
TEST(Multigrid, TheTangentsOwnVCycleKeepsGmresShortOnADeformedCube) {
  const mesh::Problem p = sheared_cube(12, 20.0);
  StaticOptions own;
  own.linear = LinearSolver::multigrid;
  own.gmres_forcing_start = 1e-2;
  StaticOptions sym = own;
  sym.multigrid.unsymmetric = false;
  sym.gmres_refactor_iterations = sym.gmres_max_iterations;
  const StaticResult a = solve_static(p, {}, own);
  const StaticResult b = solve_static(p, {}, sym);
  EXPECT_EQ(a.linear_solver, "lattice-mg-gmres");
  EXPECT_EQ(b.linear_solver, "lattice-mg-symmetrized");
  const double umax = a.displacements.rowwise().norm().maxCoeff();
  EXPECT_GT(umax, 0.1);
  EXPECT_LT((a.displacements - b.displacements).cwiseAbs().maxCoeff(), 1e-8 * umax);
  EXPECT_LT(a.linear_iterations, 140);
  EXPECT_LT(2 * a.linear_iterations, b.linear_iterations);
}

// A rebuild with the finest pattern of the last one recomputes the levels' values in place
// (the same summation order): the cycle is the one of a hierarchy built afresh, bit for bit.
TEST(Multigrid, ARebuildEqualsAFreshHierarchy) {
  const mesh::Problem p = sheared_cube(8, 20.0);
  auto model = make_model(p.mesh, p.material);
  std::vector<int> fixed;
  for (const auto& kv : mesh::dirichlet_dofs(p)) fixed.push_back(kv.first);
  const ReducedSystem rs(model->num_dofs(), fixed);
  const StaticResult r = solve_static(p);
  auto rest =
      std::make_shared<RowMajorMatrix>(rs.extract_ff_rows(model->tangent(model->rest_positions())));
  auto bent = std::make_shared<RowMajorMatrix>(rs.extract_ff_rows(model->tangent(r.x)));
  ASSERT_FALSE(numerically_symmetric(SparseMatrix(*bent)));
  auto rebuilt = make_lattice_multigrid(p.mesh.nodes, fixed);
  rebuilt->factor_unsymmetric(rest);
  rebuilt->factor_unsymmetric(bent);
  auto fresh = make_lattice_multigrid(p.mesh.nodes, fixed);
  fresh->factor_unsymmetric(bent);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(bent->rows(), -1.0, 2.0);
  const Eigen::VectorXd y = fresh->solve(b);
  EXPECT_EQ((rebuilt->solve(b) - y).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(y.norm(), 0.0);
}

// Implicit dynamics: `automatic` takes the multigrid for the unsymmetric tangent of a lattice
// with at least 3000 free DOFs and UMFPACK below. Both stop at the same Newton tolerance rtol;
// UMFPACK's exact updates land far below it, the multigrid's inexact ones (GMRES only as far
// as rtol needs) near it, so the states differ by what rtol allows: 2.0e-12 of the
// displacement at rtol 1e-9, 2.9e-9 at 1e-7 (measured). Limit: rtol / 10.
TEST(Multigrid, ImplicitDynamicsTakesTheMultigridOnLargeLattices) {
  const auto run = [](const mesh::Problem& p, LinearSolver linear) {
    auto model = make_model(p.mesh, p.material);
    DynamicsOptions o;
    o.integrator = Integrator::implicit_euler;
    o.steps = 3;
    o.dt = 50 * stable_time_step(*model, {});
    o.newton_rtol = 1e-9;
    o.linear = linear;
    return simulate(
        *model,
        DynamicsProblem::held(mesh::dirichlet_dofs(p), flatten(mesh::consistent_nodal_loads(p))),
        o);
  };
  const mesh::Problem small = cantilever(8, 2, 2, 1.0);    // 216 free DOFs
  const mesh::Problem large = cantilever(24, 6, 6, 10.0);  // 3,528 free DOFs
  EXPECT_EQ(run(small, LinearSolver::automatic).linear_solver, "umfpack");
  const DynamicsResult a = run(large, LinearSolver::automatic);
  const DynamicsResult d = run(large, LinearSolver::umfpack);
  EXPECT_EQ(a.linear_solver, "lattice-mg-gmres");
  EXPECT_EQ(d.linear_solver, "umfpack");
  EXPECT_GT(a.linear_iterations, 0);
  const double umax = (d.x - flatten(large.mesh.nodes)).cwiseAbs().maxCoeff();
  EXPECT_GT(umax, 1e-3);
  EXPECT_LT((a.x - d.x).cwiseAbs().maxCoeff(), 1e-10 * umax);
  EXPECT_EQ(run(small, LinearSolver::multigrid).linear_solver, "lattice-mg-gmres");
}

TEST(Multigrid, BadInputIsNamed) {
  const mesh::HexMesh m = block(4, 2, 2, Eigen::Vector3d::Ones());
  const auto message = [&](const Eigen::MatrixX3d& X, const std::vector<int>& fixed,
                           const MultigridOptions& o) -> std::string {
    try {
      make_lattice_multigrid(X, fixed, o);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  Eigen::MatrixX3d jitter = m.nodes;
  for (Eigen::Index i = 0; i < jitter.rows(); ++i) jitter(i, 1) += 1e-3 * static_cast<double>(i);
  EXPECT_NE(message(jitter, {}, {}).find("not on a rectilinear lattice"), std::string::npos);
  Eigen::MatrixX3d twice = m.nodes;
  twice.row(5) = twice.row(4);
  EXPECT_NE(message(twice, {}, {}).find("nodes 4 and 5 are at the same lattice point"),
            std::string::npos);
  EXPECT_NE(message(m.nodes, {3 * m.num_nodes()}, {}).find("fixed DOF"), std::string::npos);
  for (int k = 0; k < 5; ++k) {
    MultigridOptions o;
    if (k == 0) o.smoother_degree = 0;
    if (k == 1) o.smoother_range = 1.0;
    if (k == 2) o.eigen_iterations = 0;
    if (k == 3) o.coarse_max_dofs = 0;
    if (k == 4) o.coarse_sqrt_factor = -1;
    EXPECT_NE(message(m.nodes, {}, o).find("must be"), std::string::npos) << k;
  }
  auto mg = make_lattice_multigrid(m.nodes, {}, {});
  EXPECT_THROW(mg->factor(SparseMatrix(7, 7)), InputError);
}

// The rule of `automatic` for unsymmetric tangents: UMFPACK below symmetrized_min_dofs free
// DOFs, the lattice multigrid from multigrid_min_dofs on a brick lattice, the CHOLMOD-symmetrized
// iteration on a large mesh that is not a lattice (coincident nodes); the multigrid's equilibrium
// is the direct one's to the Newton tolerance.
TEST(Multigrid, AutomaticPicksTheMultigridOnLargeLattices) {
  const mesh::Problem small = cantilever(8, 2, 2, 1.0);    // 243 DOFs
  const mesh::Problem large = cantilever(24, 6, 6, 10.0);  // 3,675 DOFs
  EXPECT_EQ(solve_static(small).linear_solver, "umfpack");
  const StaticResult a = solve_static(large);
  EXPECT_EQ(a.linear_solver, "lattice-mg-gmres");
  StaticOptions direct;
  direct.linear = LinearSolver::symmetrized;
  const StaticResult d = solve_static(large, {}, direct);
  EXPECT_EQ(d.linear_solver, "cholmod-symmetrized");
  const double umax = d.displacements.cwiseAbs().maxCoeff();
  EXPECT_LT((a.displacements - d.displacements).cwiseAbs().maxCoeff(), 1e-8 * umax);
  StaticOptions never;
  never.multigrid_min_dofs = 0;
  EXPECT_EQ(solve_static(large, {}, never).linear_solver, "cholmod-symmetrized");
  // Not a lattice: two 12x6x6 blocks end to end with their own nodes on the common plane
  // (two nodes at each of its points), clamped at both far ends, loaded on top.
  mesh::Problem cut;
  const mesh::HexMesh half = block(12, 6, 6, Eigen::Vector3d::Ones());
  const auto nh = static_cast<int>(half.num_nodes());
  cut.mesh = half;
  cut.mesh.nodes.conservativeResize(2 * nh, 3);
  cut.mesh.nodes.bottomRows(nh) = half.nodes.rowwise() + Eigen::RowVector3d(12, 0, 0);
  cut.mesh.bricks.conservativeResize(2 * half.num_bricks(), 8);
  cut.mesh.bricks.bottomRows(half.num_bricks()) = half.bricks.array() + nh;
  cut.mesh.sizes.conservativeResize(2 * half.num_bricks(), 3);
  cut.mesh.sizes.bottomRows(half.num_bricks()) = half.sizes;
  cut.material = large.material;
  cut.sets["left"] = mesh::faces_on_plane(cut.mesh, 0, 0.0);
  cut.sets["right"] = mesh::faces_on_plane(cut.mesh, 0, 24.0);
  cut.sets["top"] = mesh::faces_on_plane(cut.mesh, 1, 6.0);
  for (const char* s : {"left", "right"})
    cut.dirichlet.push_back(mesh::Dirichlet{s, {true, true, true}, Eigen::Vector3d::Zero()});
  cut.tractions.push_back(mesh::SurfaceTraction{
      "top", mesh::traction_for_resultant(cut, "top", Eigen::Vector3d(0, -10, 0))});
  EXPECT_EQ(solve_static(cut).linear_solver, "cholmod-symmetrized");
}

}  // namespace
}  // namespace mssfem::mss
