// Verification of the deal.II reference: patch test, manufactured solution rates, cantilever vs
// beam theory, solver agreement, loads, VTK output and bad input.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <numbers>
#include <sstream>

#include "fem_test_util.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"

namespace fr = mssfem::fem_reference;
namespace mm = mssfem::mesh;
using fr::testing::cantilever;
using fr::testing::free_nodes;
using fr::testing::relative_difference;
using fr::testing::tension_bar;

namespace {

Eigen::Vector3d tension_exact(const mm::Problem& p, double T, const Eigen::Vector3d& x) {
  const double e = T / p.material.E, nu = p.material.nu;
  return {e * x.x(), -nu * e * x.y(), -nu * e * x.z()};
}

// Deterministic pseudo-random offset in [-1, 1]^3 of a position.
Eigen::Vector3d hash3(const Eigen::Vector3d& x) {
  auto h = [](double t) {
    const double s = std::sin(t) * 43758.5453;
    return 2 * (s - std::floor(s)) - 1;
  };
  return {h(12.9898 * x.x() + 78.233 * x.y() + 37.719 * x.z()),
          h(39.3468 * x.x() + 11.135 * x.y() + 83.155 * x.z()),
          h(73.156 * x.x() + 52.235 * x.y() + 9.151 * x.z())};
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Patch test: Q1 and Q2 reproduce a uniform tension field exactly on a distorted mesh. The
// interior vertices of the once-refined mesh (cell size 0.25) move by up to 0.06 per axis; the
// boundary stays planar so the traction and roller conditions are unchanged. Exactness is limited
// only by round-off of the direct solve (condition number ~1e3-1e4): 1e-10 of max |u|.
class PatchTest : public ::testing::TestWithParam<int> {};

TEST_P(PatchTest, UniformTensionIsExactOnDistortedMesh) {
  const double T = 2.0;
  const auto p = tension_bar(T);
  fr::FemOptions o;
  o.degree = GetParam();
  o.refinements = 1;
  o.solver = fr::FemOptions::Solver::Direct;
  o.vertex_transform = [](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    const double tol = 1e-9;
    const bool boundary = x.x() < tol || x.x() > 2 - tol || x.y() < tol || x.y() > 1 - tol ||
                          x.z() < tol || x.z() > 1 - tol;
    return boundary ? x : Eigen::Vector3d(x + 0.06 * hash3(x));
  };
  // Mesh nodes (moved, for interior ones) and arbitrary interior points.
  Eigen::MatrixX3d pts(p.mesh.num_nodes() + 20, 3);
  pts.topRows(p.mesh.num_nodes()) = p.mesh.nodes;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d r =
        0.5 * (hash3(Eigen::Vector3d(i, 0.3 * i, 1.7)) + Eigen::Vector3d::Ones());
    pts.row(p.mesh.num_nodes() + i) =
        Eigen::Vector3d(0.05 + 1.9 * r.x(), 0.05 + 0.9 * r.y(), 0.05 + 0.9 * r.z());
  }
  const auto s = fr::solve_fem(p, o, pts);
  double max_err = 0, max_u = 0;
  for (Eigen::Index i = 0; i < pts.rows(); ++i) {
    const Eigen::Vector3d ex = tension_exact(p, T, pts.row(i).transpose());
    max_err = std::max(max_err, (s.u_at_points.row(i).transpose() - ex).norm());
    max_u = std::max(max_u, ex.norm());
  }
  std::cout << "patch Q" << o.degree << ": " << s.dofs
            << " DOFs, max error / max |u| = " << max_err / max_u << "\n";
  EXPECT_LT(max_err / max_u, 1e-10);
  EXPECT_LT(s.relative_residual, 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Q1Q2, PatchTest, ::testing::Values(1, 2));

// ---------------------------------------------------------------------------------------------
// Manufactured solution on the unit cube: u = a sin(pi x) sin(pi y) sin(pi z), a = (1, -0.5,
// 0.75), zero on the whole boundary, body force f = -(mu lap u + (lambda + mu) grad div u).
// L2 error rate p + 1 (within 0.2) between the two finest meshes.
TEST(ManufacturedSolution, L2RateIsPPlusOne) {
  const double E = 1.0, nu = 0.3;
  const double lambda = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu));
  const double pi = std::numbers::pi;
  const Eigen::Vector3d a(1.0, -0.5, 0.75);
  auto exact = [=](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    return a * std::sin(pi * x.x()) * std::sin(pi * x.y()) * std::sin(pi * x.z());
  };
  auto force = [=](const Eigen::Vector3d& x) -> Eigen::Vector3d {
    const Eigen::Vector3d s(std::sin(pi * x.x()), std::sin(pi * x.y()), std::sin(pi * x.z()));
    const Eigen::Vector3d c(std::cos(pi * x.x()), std::cos(pi * x.y()), std::cos(pi * x.z()));
    const double phi = s.prod();
    Eigen::Matrix3d H;  // Hessian of phi
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        if (i == j) {
          H(i, j) = -pi * pi * phi;
        } else {
          const int k = 3 - i - j;
          H(i, j) = pi * pi * c[i] * c[j] * s[k];
        }
      }
    const Eigen::Vector3d lap = -3 * pi * pi * phi * a;
    const Eigen::Vector3d grad_div = H * a;
    return -(mu * lap + (lambda + mu) * grad_div);
  };
  mm::Problem p;
  p.mesh = mm::build_hex_mesh(mm::box_grid({0, 0, 0}, {1, 1, 1}, {2, 2, 2}));
  p.material = {E, nu, 0.0};
  p.sets["all"] = mm::faces_where(p.mesh, [](const Eigen::Vector3d&) { return true; });
  p.dirichlet.push_back({"all", {true, true, true}, Eigen::Vector3d::Zero()});
  const Eigen::MatrixX3d centre = Eigen::RowVector3d(0.5, 0.5, 0.5);

  for (int degree : {1, 2}) {
    std::vector<double> err;
    const int r0 = degree == 1 ? 1 : 0;
    for (int r = r0; r < r0 + 3; ++r) {
      fr::FemOptions o;
      o.degree = degree;
      o.refinements = r;
      o.solver = fr::FemOptions::Solver::AmgCg;
      o.cg_rtol = 1e-12;
      o.extra_body_force = force;
      o.exact_solution = exact;
      const auto s = fr::solve_fem(p, o, centre);
      err.push_back(s.l2_error);
      std::cout << "MMS Q" << degree << " r" << r << ": " << s.dofs << " DOFs, L2 error "
                << s.l2_error << ", " << s.iterations << " CG its\n";
    }
    const double rate_coarse = std::log2(err[0] / err[1]);
    const double rate = std::log2(err[1] / err[2]);
    std::cout << "MMS Q" << degree << " rates " << rate_coarse << ", " << rate << "\n";
    EXPECT_NEAR(rate, degree + 1, 0.2) << "degree " << degree;
  }
}

// ---------------------------------------------------------------------------------------------
// Cantilever under gravity: converged tip deflection between Euler-Bernoulli and Timoshenko
// (k = 5/6); Q2 on the 16x4x4 brick mesh within 1 % of the converged value.
TEST(Cantilever, TipDeflectionBetweenBeamTheoriesAndQ2Within1Percent) {
  const auto p = cantilever({16, 4, 4});
  const double L = 0.4, b = 0.1, h = 0.1, A = b * h, I = b * h * h * h / 12;
  const double E = p.material.E, G = E / (2 * (1 + p.material.nu));
  const double w = p.material.rho * 9.81 * A;  // N/m
  const double eb = w * std::pow(L, 4) / (8 * E * I);
  const double timo = eb + w * L * L / (2 * (5.0 / 6.0) * G * A);

  Eigen::MatrixX3d pts = free_nodes(p);
  const Eigen::Index tip = pts.rows();
  pts.conservativeResize(tip + 1, 3);
  pts.row(tip) = Eigen::RowVector3d(L, h / 2, b / 2);

  fr::ConvergenceOptions co;
  co.steps = {{2, 0}, {2, 1}, {3, 1}};
  co.fem.solver = fr::FemOptions::Solver::AmgCg;
  co.fem.cg_rtol = 1e-10;
  const auto ref = fr::converged_reference(p, pts, co);
  std::cout << ref.table_text();
  ASSERT_TRUE(ref.converged);
  const double tip_ref = -ref.solution.u_at_points(tip, 1);

  fr::FemOptions o;
  o.degree = 2;
  o.solver = fr::FemOptions::Solver::Direct;
  const auto q2 = fr::solve_fem(p, o, pts);
  const double tip_q2 = -q2.u_at_points(tip, 1);
  std::cout << "cantilever tip deflection: EB " << eb << ", Timoshenko " << timo << ", converged "
            << tip_ref << " (" << ref.solution.dofs << " DOFs), Q2 16x4x4 " << tip_q2 << " ("
            << q2.dofs << " DOFs), Q2 error " << (tip_q2 / tip_ref - 1) << "\n";
  EXPECT_GT(tip_ref, eb);
  EXPECT_LT(tip_ref, timo);
  EXPECT_LT(std::abs(tip_q2 / tip_ref - 1), 0.01);
  EXPECT_LT(ref.final_change, 1e-3);
}

// ---------------------------------------------------------------------------------------------
// Solvers agree: AMG-CG at rtol 1e-12 vs UMFPACK, for Q1, Q2, Q3 (AMG error <~ cond * rtol).
TEST(Solvers, AmgCgMatchesDirect) {
  // ~8k DOFs for Q1/Q2, so that ML builds several levels (below ~2k DOFs its coarse direct
  // solve makes AMG-CG exact in 1-2 iterations).
  for (int degree : {1, 2, 3}) {
    const auto p = degree == 3 ? cantilever({8, 2, 2}) : cantilever({16, 4, 4});
    const auto pts = free_nodes(p);
    fr::FemOptions o;
    o.degree = degree;
    o.refinements = degree == 1 ? 1 : 0;
    o.solver = fr::FemOptions::Solver::Direct;
    const auto direct = fr::solve_fem(p, o, pts);
    o.solver = fr::FemOptions::Solver::AmgCg;
    o.cg_rtol = 1e-12;
    const auto amg = fr::solve_fem(p, o, pts);
    const double diff = relative_difference(amg.u_at_points, direct.u_at_points);
    std::cout << "Q" << degree << ": " << amg.dofs << " DOFs, AMG " << amg.iterations
              << " its, |amg - direct| / max|u| = " << diff << "\n";
    EXPECT_LT(diff, 1e-8);
    EXPECT_EQ(direct.solver, "direct-umfpack");
    EXPECT_EQ(amg.solver, "amg-cg");
    EXPECT_GT(amg.iterations, 0);
    EXPECT_LT(amg.iterations, 200);  // six rigid-body modes: tens of iterations, not hundreds
  }
}

// Point loads equal to the Q1-consistent traction loads give the same Q1 solution (same discrete
// right-hand side): tests point loads, node-only sets and traction assembly together.
TEST(Loads, PointLoadsEqualConsistentTractionForQ1) {
  const double T = 3.0;
  auto with_traction = tension_bar(T);
  auto with_points = tension_bar(T);
  with_points.tractions.clear();
  const double a = 0.5 * 0.5;  // end-face brick area
  auto on_end = [&](int n_faces) {
    return mm::nodes_where(with_points.mesh, [=](const Eigen::Vector3d& x) {
      if (std::abs(x.x() - 2) > 1e-9) return false;
      const bool ey = x.y() < 1e-9 || x.y() > 1 - 1e-9, ez = x.z() < 1e-9 || x.z() > 1 - 1e-9;
      const int faces = (ey ? 1 : 2) * (ez ? 1 : 2);
      return faces == n_faces;
    });
  };
  for (int n : {1, 2, 4}) {
    const std::string name = "end" + std::to_string(n);
    with_points.sets[name] = on_end(n);
    with_points.point_loads.push_back({name, Eigen::Vector3d(T * a * n / 4, 0, 0)});
  }
  fr::FemOptions o;
  o.solver = fr::FemOptions::Solver::Direct;
  const auto s1 = fr::solve_fem(with_traction, o, with_traction.mesh.nodes);
  const auto s2 = fr::solve_fem(with_points, o, with_points.mesh.nodes);
  EXPECT_LT(relative_difference(s2.u_at_points, s1.u_at_points), 1e-12);
  // and both are the exact field (Q1 patch test on the undistorted mesh)
  EXPECT_NEAR(s1.u_at_points.col(0).maxCoeff(), 2 * T / 1000.0, 1e-12);
}

// Gravity resultant: the reaction balances rho g V, checked through the exact solution of a
// column hanging under its own weight would need Q2; here the load direction and linearity.
TEST(Loads, GravityScalesLinearly) {
  auto p = cantilever({8, 2, 2});
  const auto pts = free_nodes(p);
  fr::FemOptions o;
  o.degree = 2;
  o.solver = fr::FemOptions::Solver::Direct;
  const auto s1 = fr::solve_fem(p, o, pts);
  p.gravity = Eigen::Vector3d(0, -2 * 9.81, 0);
  const auto s2 = fr::solve_fem(p, o, pts);
  EXPECT_LT(relative_difference(s2.u_at_points, 2 * s1.u_at_points), 1e-12);
  EXPECT_LT(s1.u_at_points.col(1).maxCoeff(), 1e-12);  // everything sags (-y)
}

// ---------------------------------------------------------------------------------------------
TEST(Output, VtuHasDisplacementStressAndVonMises) {
  const auto p = cantilever({4, 1, 1});
  const auto dir = std::filesystem::temp_directory_path() / "mssfem_fem_vtu_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "cantilever.vtu").string();
  std::filesystem::remove(path);
  fr::FemOptions o;
  o.degree = 2;
  const auto s = fr::solve_fem(p, o, free_nodes(p), path);
  ASSERT_TRUE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  for (const char* name : {"displacement", "sigma_xx", "sigma_xy", "von_mises"})
    EXPECT_NE(text.str().find(name), std::string::npos) << name;
  EXPECT_GE(s.output_s, 0.0);
}

// ---------------------------------------------------------------------------------------------
// Bad input: clear errors naming the problem.
template <class E, class F>
std::string error_of(F f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(BadInput, UnknownBoundarySet) {
  auto p = cantilever({4, 1, 1});
  p.dirichlet[0].set = "clammp";
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, free_nodes(p)); });
  EXPECT_NE(msg.find("clammp"), std::string::npos) << msg;
}

TEST(BadInput, LoadOnEmptySet) {
  auto p = cantilever({4, 1, 1});
  p.sets["nothing"] = mm::faces_on_plane(p.mesh, 0, 7.0);  // no face there
  p.tractions.push_back({"nothing", Eigen::Vector3d(1, 0, 0)});
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, free_nodes(p)); });
  EXPECT_NE(msg.find("nothing"), std::string::npos) << msg;
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
}

TEST(BadInput, UnconstrainedModel) {
  auto p = cantilever({4, 1, 1});
  p.dirichlet.clear();
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, free_nodes(p)); });
  EXPECT_NE(msg.find("rigid-body"), std::string::npos) << msg;
}

TEST(BadInput, DirichletLeavingRotationFree) {
  auto p = cantilever({4, 1, 1});
  p.sets["one_node"] =
      mm::nodes_where(p.mesh, [](const Eigen::Vector3d& x) { return x.norm() < 1e-9; });
  p.dirichlet = {{"one_node", {true, true, true}, Eigen::Vector3d::Zero()}};
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, free_nodes(p)); });
  EXPECT_NE(msg.find("rigid-body mode free"), std::string::npos) << msg;
  EXPECT_NE(msg.find("rotation"), std::string::npos) << msg;
}

TEST(BadInput, FaceInTwoUsedSets) {
  auto p = cantilever({4, 2, 2});
  p.sets["lower_clamp"] = mm::faces_where(
      p.mesh, [](const Eigen::Vector3d& c) { return c.x() < 1e-9 && c.y() < 0.05; });
  p.tractions.push_back({"lower_clamp", Eigen::Vector3d(1, 0, 0)});
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, free_nodes(p)); });
  EXPECT_NE(msg.find("clamp"), std::string::npos) << msg;
  EXPECT_NE(msg.find("lower_clamp"), std::string::npos) << msg;
}

TEST(BadInput, SamplePointOutsideMesh) {
  auto p = cantilever({4, 1, 1});
  const Eigen::MatrixX3d pts = Eigen::RowVector3d(0.5, 0.05, 0.05);  // beyond x = 0.4
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, {}, pts); });
  EXPECT_NE(msg.find("outside"), std::string::npos) << msg;
}

TEST(BadInput, BadDegree) {
  auto p = cantilever({4, 1, 1});
  fr::FemOptions o;
  o.degree = 4;
  const auto msg = error_of<mssfem::InputError>([&] { fr::solve_fem(p, o, free_nodes(p)); });
  EXPECT_NE(msg.find("degree"), std::string::npos) << msg;
}

TEST(BadInput, AmgNotConvergingWithinIterationLimit) {
  auto p = cantilever({16, 4, 4});  // 8k DOFs: several AMG levels
  fr::FemOptions o;
  o.degree = 2;
  o.solver = fr::FemOptions::Solver::AmgCg;
  o.cg_rtol = 1e-14;
  o.max_iterations = 2;
  const auto msg = error_of<mssfem::SolverError>([&] { fr::solve_fem(p, o, free_nodes(p)); });
  EXPECT_NE(msg.find("did not converge within 2 iterations"), std::string::npos) << msg;
}

TEST(BadInput, UnconvergedReferenceIsFlagged) {
  const auto p = cantilever({4, 1, 1});
  fr::ConvergenceOptions co;
  co.steps = {{1, 0}, {1, 1}};
  co.tolerance = 1e-6;
  const auto msg =
      error_of<mssfem::SolverError>([&] { fr::converged_reference(p, free_nodes(p), co); });
  EXPECT_NE(msg.find("NOT CONVERGED"), std::string::npos) << msg;
  co.require_converged = false;
  const auto ref = fr::converged_reference(p, free_nodes(p), co);
  EXPECT_FALSE(ref.converged);
  EXPECT_EQ(ref.table.size(), 2u);
  EXPECT_GT(ref.final_change, 1e-6);
}
