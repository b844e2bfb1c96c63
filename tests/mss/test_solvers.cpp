// Static Newton (all linear solvers, Problem entry point, load stepping) against damped dynamic
// relaxation; velocity Verlet energy conservation; implicit Euler and damping.
#include <gtest/gtest.h>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/solvers/reduced.hpp"

namespace mssfem::mss {
namespace {

using testing::block;
using testing::cantilever;

double rel_diff(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

TEST(StaticSolver, NewtonAndDynamicRelaxationAgree) {
  const mesh::Problem p = cantilever(2, 2, 2, 5.0);  // tip deflection ~1 % of the length
  for (CorrectiveRule rule : {CorrectiveRule::deformation, CorrectiveRule::trace}) {
    ModelOptions mo;
    mo.rule = rule;
    const StaticResult newton = solve_static(p, mo);
    EXPECT_EQ(newton.linear_solver, rule == CorrectiveRule::trace ? "cholmod" : "umfpack");
    EXPECT_LE(newton.iterations.at(0), 8);  // quadratic convergence from a moderate load
    EXPECT_LT(newton.residuals.at(0).back(), 1e-10 * 5.0 * 1.5);
    auto model = make_model(p.mesh, p.material, mo);
    RelaxationOptions ro;
    ro.rtol = 1e-12;
    const RelaxationResult dr = dynamic_relaxation(*model, flatten(mesh::consistent_nodal_loads(p)),
                                                   mesh::dirichlet_dofs(p), ro);
    // Both stop at residual <= 1e-10 / 1e-12 of the load; with a condition number ~1e3 the
    // displacements agree far below 1e-6.
    EXPECT_LT(rel_diff(dr.displacements, newton.displacements), 1e-6) << to_string(rule);
    EXPECT_GT(dr.steps, 10);
  }
}

TEST(StaticSolver, LinearSolversAgree) {
  const mesh::Problem p = cantilever(3, 2, 2, 2.0);
  ModelOptions mo;
  mo.rule = CorrectiveRule::trace;  // symmetric: every solver applies
  StaticOptions so;
  so.linear = LinearSolver::cholmod;
  const StaticResult a = solve_static(p, mo, so);
  so.linear = LinearSolver::umfpack;
  const StaticResult b = solve_static(p, mo, so);
  so.linear = LinearSolver::iterative;
  const StaticResult c = solve_static(p, mo, so);
  EXPECT_EQ(a.linear_solver, "cholmod");
  EXPECT_EQ(b.linear_solver, "umfpack");
  EXPECT_EQ(c.linear_solver, "cg");
  EXPECT_LT(rel_diff(b.displacements, a.displacements), 1e-8);
  EXPECT_LT(rel_diff(c.displacements, a.displacements), 1e-8);
  mo.rule = CorrectiveRule::deformation;  // unsymmetric: BiCGSTAB vs UMFPACK
  so.linear = LinearSolver::umfpack;
  const StaticResult d = solve_static(p, mo, so);
  so.linear = LinearSolver::iterative;
  const StaticResult e = solve_static(p, mo, so);
  EXPECT_EQ(e.linear_solver, "bicgstab");
  EXPECT_LT(rel_diff(e.displacements, d.displacements), 1e-8);
}

// The row-major reduction and the in-place symmetric part are the same matrices as the
// column-major reduction and (A + A^T) / 2, bit for bit: an unsymmetric tangent (deformed,
// `deformation` rule) with single-component (roller) Dirichlet DOFs, and a matrix whose pattern
// is not symmetric (the fallback path).
TEST(ReducedSystem, RowReductionAndSymmetricPartAreExact) {
  const mesh::HexMesh m = block(3, 2, 2, Eigen::Vector3d::Ones());
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  Eigen::VectorXd x = model->rest_positions();
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 0.02 * std::sin(1.7 * static_cast<double>(i));
  const SparseMatrix K = model->tangent(x);
  std::vector<int> fixed;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 0) == 0.0) fixed.push_back(3 * n + (n % 3));  // one component per node
  const ReducedSystem rs(model->num_dofs(), fixed);
  const SparseMatrix A = rs.extract_ff(K);
  const RowMajorMatrix Ar = rs.extract_ff_rows(K);
  ASSERT_GT((A - SparseMatrix(A.transpose())).norm(), 1e-6 * A.norm());  // unsymmetric
  EXPECT_EQ((SparseMatrix(Ar) - A).norm(), 0.0);
  EXPECT_EQ(Ar.nonZeros(), A.nonZeros());
  EXPECT_EQ((rs.extract_ff_rows(K) - Ar).norm(), 0.0);  // cached pattern, same values
  const SparseMatrix At = A.transpose();
  const SparseMatrix ref = 0.5 * (A + At);
  for (const SparseMatrix& S : {symmetric_part(A), symmetric_part(Ar)}) {
    EXPECT_EQ((S - ref).norm(), 0.0);
    EXPECT_EQ((S - SparseMatrix(S.transpose())).norm(), 0.0);
  }
  SparseMatrix U(3, 3);  // structurally unsymmetric
  U.insert(0, 0) = 2.0;
  U.insert(1, 0) = 1.0;
  U.insert(1, 1) = 3.0;
  U.insert(2, 2) = 4.0;
  U.insert(2, 1) = -1.0;
  U.makeCompressed();
  const ReducedSystem all(3, {});
  EXPECT_EQ((SparseMatrix(all.extract_ff_rows(U)) - U).norm(), 0.0);
  const SparseMatrix Ut = U.transpose();
  EXPECT_EQ((symmetric_part(U) - SparseMatrix(0.5 * (U + Ut))).norm(), 0.0);
}

// The in-place reduction overwrites only values when the pattern is the cached one (the static
// solver shares these rows with its preconditioner), and rebuilds otherwise.
TEST(ReducedSystem, InPlaceRowReductionKeepsThePatternAndTakesTheNewValues) {
  const mesh::HexMesh m = block(3, 2, 2, Eigen::Vector3d::Ones());
  auto model = make_model(m, mesh::Material{1000.0, 0.3, 1.0});
  std::vector<int> fixed;
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 0) == 0.0)
      for (int c = 0; c < 3; ++c) fixed.push_back(3 * n + c);
  const ReducedSystem rs(model->num_dofs(), fixed);
  Eigen::VectorXd x = model->rest_positions();
  RowMajorMatrix A;
  EXPECT_FALSE(rs.extract_ff_rows_into(model->tangent(x), A));  // empty: built
  const int* inner_before = A.innerIndexPtr();
  const double* storage = A.valuePtr();
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] += 0.03 * std::cos(0.9 * static_cast<double>(i));
  const SparseMatrix K = model->tangent(x);
  EXPECT_TRUE(rs.extract_ff_rows_into(K, A));
  EXPECT_EQ(A.innerIndexPtr(), inner_before);  // same arrays, no reallocation
  EXPECT_EQ(A.valuePtr(), storage);
  EXPECT_EQ((SparseMatrix(A) - rs.extract_ff(K)).norm(), 0.0);
  RowMajorMatrix wrong(4, 4);  // another shape: replaced
  EXPECT_FALSE(rs.extract_ff_rows_into(K, wrong));
  EXPECT_EQ((SparseMatrix(wrong) - rs.extract_ff(K)).norm(), 0.0);
}

// Eisenstat-Walker tolerances change only how accurately each Newton step is solved, not the
// equilibrium: both runs stop at |r| <= 1e-10 |load|, so they agree as the solvers above do.
TEST(StaticSolver, EisenstatWalkerForcingReachesTheSameEquilibrium) {
  const mesh::Problem p = cantilever(8, 2, 2, 20.0);  // unsymmetric `deformation` tangent
  StaticOptions so;
  so.linear = LinearSolver::symmetrized;
  const StaticResult fixed = solve_static(p, {}, so);
  so.gmres_forcing_start = 1e-2;
  const StaticResult forced = solve_static(p, {}, so);
  EXPECT_EQ(forced.linear_solver, "cholmod-symmetrized");
  EXPECT_LT(rel_diff(forced.displacements, fixed.displacements), 1e-8);
}

TEST(StaticSolver, LargeDeflectionWithLoadStepsIsPathIndependent) {
  // Tip load giving a deflection ~25 % of the length: geometrically nonlinear.
  const mesh::Problem p = cantilever(4, 2, 2, 60.0);
  StaticOptions so;
  so.load_steps = 5;
  const StaticResult a = solve_static(p, {}, so);
  so.load_steps = 10;
  const StaticResult b = solve_static(p, {}, so);
  EXPECT_EQ(a.iterations.size(), 5u);
  EXPECT_EQ(b.iterations.size(), 10u);
  const double tip = -a.displacements.col(2).minCoeff();
  EXPECT_GT(tip, 0.5);
  EXPECT_LT(rel_diff(a.displacements, b.displacements), 1e-8);
}

// The watchdog lets the first full step raise |r| (the geometric terms of a 40 N tip load: the
// step from rest lands near the equilibrium with 5.7 times the residual); backtracking instead
// creeps along it. Both stop at |r| <= 1e-10 |load|, so the equilibria agree to 1e-8.
TEST(StaticSolver, WatchdogTakesARisingFirstStepAndReachesTheSameEquilibrium) {
  const mesh::Problem p = cantilever(4, 2, 2, 40.0);
  StaticOptions so;
  const StaticResult watched = solve_static(p, {}, so);
  so.watchdog_growth = 1;
  const StaticResult plain = solve_static(p, {}, so);
  ASSERT_GE(watched.residuals[0].size(), 2u);
  EXPECT_GT(watched.residuals[0][1], 2 * watched.residuals[0][0]);  // the rising step was taken
  for (size_t i = 1; i < plain.residuals[0].size(); ++i)
    EXPECT_LT(plain.residuals[0][i], plain.residuals[0][i - 1]);  // monotone without it
  EXPECT_LT(watched.iterations[0], plain.iterations[0]);
  EXPECT_LT(rel_diff(watched.displacements, plain.displacements), 1e-8);
}

// A watched step the next full step cannot repair (200 N: |r| grows 26 times) is undone: the
// iteration backtracks from the watched point as plain backtracking does, one solve later.
TEST(StaticSolver, FailedWatchdogStepIsUndoneAndBacktracked) {
  const mesh::Problem p = cantilever(4, 2, 2, 200.0);
  StaticOptions so;
  so.watchdog_growth = 1e3;
  const StaticResult watched = solve_static(p, {}, so);
  so.watchdog_growth = 1;
  const StaticResult plain = solve_static(p, {}, so);
  const std::vector<double>& h = watched.residuals[0];
  ASSERT_GE(h.size(), 3u);
  EXPECT_GT(h[1], 10 * h[0]);                             // taken,
  EXPECT_NEAR(h[2], plain.residuals[0][1], 1e-9 * h[0]);  // then undone: plain's second iterate
  EXPECT_EQ(watched.iterations[0], plain.iterations[0] + 1);
  EXPECT_LT(rel_diff(watched.displacements, plain.displacements), 1e-8);
}

TEST(StaticSolver, PrescribedDisplacementIsRampedAndHeld) {
  mesh::Problem p = cantilever(2, 1, 2, 0.0);
  p.tractions.clear();
  p.sets["pull"] = mesh::faces_on_plane(p.mesh, 0, 2.0);
  p.dirichlet.push_back(mesh::Dirichlet{"pull", {true, false, false}, Eigen::Vector3d(0.02, 0, 0)});
  StaticOptions so;
  so.load_steps = 4;
  const StaticResult r = solve_static(p, {}, so);
  for (int n : p.sets.at("pull").nodes) EXPECT_NEAR(r.displacements(n, 0), 0.02, 1e-14);
  // Reaction balance: the pull force equals minus the clamp force along x.
  double pull = 0, clamp = 0;
  for (int n : p.sets.at("pull").nodes) pull += r.reactions(3 * n);
  for (int n : p.sets.at("clamp").nodes) clamp += r.reactions(3 * n);
  EXPECT_GT(std::abs(pull), 0.0);
  EXPECT_NEAR(pull + clamp, 0.0, 1e-9 * std::abs(pull));
}

TEST(Dynamics, VelocityVerletConservesEnergyOfFreeVibration) {
  // Springs only (rule none): the spring energy is the full potential.
  const mesh::Problem p = cantilever(2, 2, 1, 2.0);
  ModelOptions mo;
  mo.rule = CorrectiveRule::none;
  auto model = make_model(p.mesh, p.material, mo);
  const auto bc = mesh::dirichlet_dofs(p);
  const StaticResult pre = solve_static(*model, flatten(mesh::consistent_nodal_loads(p)), bc);
  DynamicsOptions o;
  o.integrator = Integrator::velocity_verlet;
  o.steps = 1000;
  const double dt_stable = stable_time_step(*model, {});
  o.dt = 0.05 * dt_stable;
  int calls = 0;
  o.callback = [&](const DynamicsState&) { return ++calls > 0; };
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model->num_dofs());
  DynamicsProblem released = DynamicsProblem::held(bc, zero);
  released.x0 = pre.x;
  const DynamicsResult r = simulate(*model, released, o);
  EXPECT_EQ(r.steps, 1000);
  EXPECT_EQ(calls, 1001);
  const double E0 = r.total_energy.front();
  double dev = 0;
  for (double e : r.total_energy) dev = std::max(dev, std::abs(e - E0));
  // Verlet's energy error is bounded, ~(omega dt)^2 / 8 of the energy of each mode; the release
  // from a static deflection puts the energy in the low modes.
  EXPECT_LT(dev / E0, 1e-4);
  EXPECT_GT(r.time, 0.0);
  // The structure moved: some kinetic energy appeared.
  EXPECT_GT((r.x - pre.x).norm(), 1e-3 * (pre.x - model->rest_positions()).norm());
}

TEST(Dynamics, ImplicitEulerAndDampingReachStaticEquilibrium) {
  const mesh::Problem p = cantilever(2, 2, 2, 5.0);
  auto model = make_model(p.mesh, p.material);
  const Eigen::VectorXd f = flatten(mesh::consistent_nodal_loads(p));
  const auto bc = mesh::dirichlet_dofs(p);
  const StaticResult st = solve_static(*model, f, bc);
  DynamicsOptions o;
  o.integrator = Integrator::implicit_euler;
  o.dt = 200 * stable_time_step(*model, {});  // far above the explicit limit: implicit is fine
  o.steps = 300;
  const DynamicsResult r = simulate(*model, DynamicsProblem::held(bc, f), o);
  EXPECT_LT(rel_diff(unflatten(r.x - model->rest_positions()), st.displacements), 1e-6);
  // Mass- and stiffness-proportional damping with symplectic Euler also settles there.
  DynamicsOptions d;
  d.integrator = Integrator::symplectic_euler;
  d.alpha = 2.0;
  d.beta = 1e-3;
  d.steps = 20000;
  const DynamicsResult s = simulate(*model, DynamicsProblem::held(bc, f), d);
  EXPECT_LT(s.dt, stable_time_step(*model, {}, d.alpha, d.beta) + 1e-15);
  EXPECT_LT(rel_diff(unflatten(s.x - model->rest_positions()), st.displacements), 1e-4);
}

// Modified Newton (factor kept across iterations and steps) solves the same implicit Euler
// equations as full Newton: the trajectories agree to the Newton tolerance (the per-step
// residual bound 1e-10 of the force scale, amplified by at most the step count), with fewer
// factorizations than iterations.
TEST(Dynamics, ImplicitEulerFactorReuseMatchesFullNewton) {
  const mesh::Problem p = cantilever(4, 2, 2, 5.0);
  auto model = make_model(p.mesh, p.material);
  const Eigen::VectorXd f = flatten(mesh::consistent_nodal_loads(p));
  const auto bc = mesh::dirichlet_dofs(p);
  DynamicsOptions o;
  o.integrator = Integrator::implicit_euler;
  o.dt = 50 * stable_time_step(*model, {});
  o.steps = 20;
  o.reuse_factor_rate = 0;  // full Newton
  const DynamicsProblem held = DynamicsProblem::held(bc, f);
  const DynamicsResult full = simulate(*model, held, o);
  o.reuse_factor_rate = 0.2;
  const DynamicsResult reuse = simulate(*model, held, o);
  EXPECT_EQ(full.factorizations, full.newton_iterations);
  EXPECT_LT(reuse.factorizations, reuse.newton_iterations / 2);
  const Eigen::VectorXd u = full.x - model->rest_positions();
  EXPECT_LT((reuse.x - full.x).norm(), 1e-6 * u.norm());
  o.reuse_factor_rate = 1.0;  // outside [0, 1)
  EXPECT_THROW(simulate(*model, held, o), mssfem::InputError);
}

// The explicit driven run on a brick lattice goes through ExplicitStepper's one-pass step; with
// lattice_stepper off, through forces() and flat updates. Both agree to round-off: positions,
// velocities, the energy history, drive work and dissipation, for both explicit schemes, with
// damping, a dragged end and a time-dependent load.
TEST(Driven, LatticeStepperMatchesFlatSteps) {
  const mesh::HexMesh bar = block(8, 3, 2, Eigen::Vector3d(0.02, 0.02, 0.025));
  auto model = make_model(bar, mesh::Material{2e5, 0.3, 1000});
  PrescribedMotion motion;  // clamped x = 0 face; the x = max face dragged sideways and along
  for (int i = 0; i < bar.num_nodes(); ++i)
    if (bar.nodes(i, 0) < 1e-12 || bar.nodes(i, 0) > 0.16 - 1e-12)
      for (int r = 0; r < 3; ++r) motion.dofs.push_back(3 * i + r);
  motion.displacement = [&](double t) {
    Eigen::VectorXd u = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(motion.dofs.size()));
    for (size_t k = 0; k < motion.dofs.size(); ++k)
      if (bar.nodes(motion.dofs[k] / 3, 0) > 0.1)
        u(static_cast<Eigen::Index>(k)) =
            Eigen::Vector3d(0.004, 0.01, 0)(motion.dofs[k] % 3) * std::sin(8 * t);
    return u;
  };
  const int n = model->num_dofs();
  auto load = [&](double t) {  // a pulsing downward load on every node
    Eigen::VectorXd f = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n / 3; ++i) f(3 * i + 2) = -0.02 * (1 + std::cos(5 * t));
    return f;
  };
  for (const Integrator in : {Integrator::velocity_verlet, Integrator::symplectic_euler}) {
    DynamicsOptions o;
    o.integrator = in;
    o.steps = 300;
    o.alpha = 3;
    o.lattice_stepper = true;
    const DynamicsProblem dragged{motion, {{}, load}, {}, {}};
    const DynamicsResult a = simulate(*model, dragged, o);
    o.lattice_stepper = false;
    const DynamicsResult b = simulate(*model, dragged, o);
    EXPECT_TRUE(a.lattice_stepper);
    EXPECT_FALSE(b.lattice_stepper);
    ASSERT_EQ(a.steps, 300);
    ASSERT_EQ(b.steps, 300);
    const double u = (a.x - model->rest_positions()).cwiseAbs().maxCoeff();
    EXPECT_GT(u, 1e-3);
    EXPECT_LT((a.x - b.x).cwiseAbs().maxCoeff(), 1e-11 * u);
    EXPECT_LT((a.v - b.v).cwiseAbs().maxCoeff(), 1e-11 * a.v.cwiseAbs().maxCoeff());
    ASSERT_EQ(a.total_energy.size(), b.total_energy.size());
    double emax = 0, de = 0;
    for (size_t s = 0; s < a.total_energy.size(); ++s) {
      emax = std::max(emax, std::abs(a.total_energy[s]));
      de = std::max(de, std::abs(a.total_energy[s] - b.total_energy[s]));
    }
    std::printf("%s: max |u| %.3g m, |x_a - x_b| %.2g m, energy %.2g of %.3g J\n",
                in == Integrator::velocity_verlet ? "velocity Verlet" : "symplectic Euler", u,
                (a.x - b.x).cwiseAbs().maxCoeff(), de, emax);
    EXPECT_LT(de, 1e-11 * emax);
    EXPECT_NEAR(a.drive_work, b.drive_work, 1e-11 * std::abs(a.drive_work));
    EXPECT_NEAR(a.dissipated, b.dissipated, 1e-11 * a.dissipated);
    EXPECT_GT(a.dissipated, 0);
  }
}

}  // namespace
}  // namespace mssfem::mss
