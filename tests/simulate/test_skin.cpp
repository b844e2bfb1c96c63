// Skin binding and interpolation; voxelized volume of a closed surface.
#include <gtest/gtest.h>

#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/skin.hpp"
#include "sim_test_util.hpp"

using namespace mssfem;

TEST(Skin, ReproducesTheSurfaceAtRest) {
  const auto s = sim_test::sphere(0.5, 24, 48, Eigen::Vector3d(0.1, -0.2, 0.3));
  mesh::SurfaceReport rep;
  const auto grid = mesh::voxelize(s, Eigen::Vector3d::Constant(0.1), &rep);
  const auto m = mesh::build_hex_mesh(grid);
  const auto b = mesh::bind_skin(m, grid, s.vertices);
  ASSERT_EQ(b.brick.size(), static_cast<size_t>(s.vertices.rows()));
  EXPECT_GT(b.extrapolated, 0);  // coarse bricks: many vertices lie outside every brick
  const Eigen::MatrixX3d x = mesh::skin_positions(m, b, m.nodes);
  EXPECT_LE((x - s.vertices).cwiseAbs().maxCoeff(), 1e-12);
  // Vertices outside the bricks are bound to a brick no farther than one brick diagonal.
  EXPECT_LE(b.max_outside, 0.1 * std::sqrt(3.0));
}

TEST(Skin, FollowsAffineMotionsExactly) {
  const auto s = sim_test::sphere(0.5, 16, 32);
  const auto grid = mesh::voxelize(s, Eigen::Vector3d::Constant(0.125));
  const auto m = mesh::build_hex_mesh(grid);
  const auto b = mesh::bind_skin(m, grid, s.vertices);
  Eigen::Matrix3d A;
  A << 1.1, 0.2, -0.1, 0.05, 0.9, 0.3, -0.2, 0.1, 1.2;
  const Eigen::RowVector3d t(0.3, -0.4, 0.5);
  const Eigen::MatrixX3d nodes = (m.nodes * A.transpose()).rowwise() + t;
  const Eigen::MatrixX3d expect = (s.vertices * A.transpose()).rowwise() + t;
  EXPECT_LE((mesh::skin_positions(m, b, nodes) - expect).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Skin, VertexInsideABrickUsesIt) {
  const auto s = sim_test::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.5, 0.5));
  const auto grid = mesh::voxelize(s, Eigen::Vector3d::Constant(0.25));
  const auto m = mesh::build_hex_mesh(grid);
  ASSERT_EQ(m.num_bricks(), 4 * 2 * 2);
  const auto b = mesh::bind_skin(m, grid, s.vertices);
  EXPECT_EQ(b.extrapolated, 0);  // the box's corners are brick corners
  for (Eigen::Index v = 0; v < b.local.rows(); ++v)
    for (int d = 0; d < 3; ++d) {
      EXPECT_GE(b.local(v, d), -1e-12);
      EXPECT_LE(b.local(v, d), 1 + 1e-12);
    }
}

TEST(Voxelize, BrickVolumeMatchesEnclosedVolume) {
  const auto s = sim_test::sphere(1.0, 30, 60);
  mesh::SurfaceReport rep;
  const double h = 0.1;
  const auto grid = mesh::voxelize(s, Eigen::Vector3d::Constant(h), &rep);
  EXPECT_EQ(rep.boundary_edges, 0);
  EXPECT_EQ(rep.components, 1);
  const double vol = grid.count() * h * h * h;
  EXPECT_NEAR(vol / rep.enclosed_volume, 1.0, 0.05) << grid.count() << " bricks";
}
