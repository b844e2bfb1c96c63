#include <gtest/gtest.h>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"

using namespace mssfem::mesh;

namespace {
Problem cantilever(const Resolution& res) {
  Problem p;
  p.mesh = build_hex_mesh(box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, res));
  p.material = {1000.0, 0.3, 0.0125};
  p.sets["clamped_end"] = faces_on_plane(p.mesh, 0, 0.0);
  p.sets["top"] = faces_on_plane(p.mesh, 1, 0.1);
  p.dirichlet.push_back({"clamped_end", {true, true, true}, Eigen::Vector3d::Zero()});
  return p;
}
}  // namespace

TEST(Problem, BoundarySetsPickExactlyThePlaneNodes) {
  const Problem p = cantilever({8, 2, 3});
  const BoundarySet& s = p.set("clamped_end");
  EXPECT_EQ(s.faces.size(), 2u * 3u);
  ASSERT_EQ(s.nodes.size(), 3u * 4u);
  int on_plane = 0;
  for (int i = 0; i < p.mesh.num_nodes(); ++i) on_plane += std::abs(p.mesh.nodes(i, 0)) < 1e-12;
  EXPECT_EQ(on_plane, 12);
  for (int n : s.nodes) EXPECT_LT(std::abs(p.mesh.nodes(n, 0)), 1e-12);
  EXPECT_NEAR(set_area(p.mesh, s), 0.01, 1e-15);
  // Interior planes have no boundary faces.
  EXPECT_TRUE(faces_on_plane(p.mesh, 0, 0.2).faces.empty());
}

TEST(Problem, TractionResultantIsExact) {
  Problem p = cantilever({8, 2, 3});
  const Eigen::Vector3d resultant(2e-6, -1e-6, 3e-7);
  p.tractions.push_back({"top", traction_for_resultant(p, "top", resultant)});
  const Eigen::MatrixX3d f = consistent_nodal_loads(p);
  const Eigen::Vector3d total = f.colwise().sum();
  EXPECT_LT((total - resultant).norm(), 1e-12 * resultant.norm());
  // Q1-consistent: a corner node of the top face gets 1/4 of one face's force.
  const BoundarySet& top = p.set("top");
  const double face_force_x = resultant.x() / static_cast<double>(top.faces.size());
  const int corner = p.mesh.bricks(top.faces.front().brick, 2);  // (0, 0.1, 0): on one face only
  EXPECT_NEAR(f(corner, 0), 0.25 * face_force_x, 1e-12 * face_force_x);
}

TEST(Problem, GravityResultantIsRhoGV) {
  Problem p = cantilever({16, 4, 4});
  p.gravity = Eigen::Vector3d(0, -9.81, 0);
  const Eigen::MatrixX3d f = consistent_nodal_loads(p);
  const double expected = -p.material.rho * 9.81 * 0.4 * 0.1 * 0.1;
  EXPECT_LT(std::abs(f.col(1).sum() - expected), 1e-12 * std::abs(expected));
  EXPECT_EQ(f.col(0).cwiseAbs().maxCoeff(), 0.0);
  // An interior node is a corner of 8 bricks: rho g V.
  const double V = p.mesh.sizes.row(0).prod();
  EXPECT_NEAR(f.col(1).minCoeff(), -p.material.rho * 9.81 * V, 1e-12 * p.material.rho * 9.81 * V);
}

TEST(Problem, DirichletDofs) {
  Problem p = cantilever({2, 1, 1});
  p.sets["tip"] = nodes_where(p.mesh, [](const Eigen::Vector3d& x) { return x.x() > 0.4 - 1e-12; });
  p.dirichlet.push_back({"tip", {false, true, false}, Eigen::Vector3d(0, -0.01, 0)});
  const auto dofs = dirichlet_dofs(p);
  EXPECT_EQ(dofs.size(), 4u * 3u + 4u);
  for (int n : p.set("tip").nodes) EXPECT_DOUBLE_EQ(dofs.at(3 * n + 1), -0.01);
}

TEST(Problem, BadInputNamesTheInput) {
  Problem p = cantilever({4, 1, 1});
  EXPECT_NO_THROW(validate(p));
  const auto expect_message = [](const Problem& q, const std::string& needle) {
    try {
      validate(q);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const mssfem::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  Problem q = p;
  q.material.nu = 0.5;
  expect_message(q, "nu = 0.5");
  q = p;
  q.material.nu = -1.0;
  expect_message(q, "-1 < nu < 0.5");
  q = p;
  q.material.E = 0.0;
  expect_message(q, "E = 0");
  q = p;
  q.material.rho = -1.0;
  expect_message(q, "rho = -1");
  q = p;
  q.dirichlet.push_back({"base", {true, true, true}, Eigen::Vector3d::Zero()});
  expect_message(q, "'base' is not defined");
  q = p;
  q.sets["nothing"] = faces_on_plane(q.mesh, 2, 7.0);
  q.tractions.push_back({"nothing", Eigen::Vector3d(1, 0, 0)});
  expect_message(q, "'nothing', which selects no node");
  q = p;
  q.material.rho = 0.0;
  q.gravity = Eigen::Vector3d(0, -9.81, 0);
  expect_message(q, "density rho > 0");
}
