#include <gtest/gtest.h>

#include <set>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"

using namespace mssfem::mesh;

namespace {
// Merged nodes are unique: no two nodes share a position.
void expect_unique_nodes(const HexMesh& m) {
  std::set<std::array<long long, 3>> seen;
  for (int i = 0; i < m.num_nodes(); ++i) {
    std::array<long long, 3> key;
    for (int d = 0; d < 3; ++d) key[static_cast<size_t>(d)] = std::llround(m.nodes(i, d) * 1e9);
    EXPECT_TRUE(seen.insert(key).second) << "duplicate node at " << m.nodes.row(i);
  }
}
}  // namespace

TEST(Geometry, BoxCountsAndCornerOrder) {
  const HexMesh m = build_hex_mesh(box_grid({0, 0, 0}, {0.4, 0.1, 0.1}, {4, 2, 3}));
  EXPECT_EQ(m.num_bricks(), 4 * 2 * 3);
  EXPECT_EQ(m.num_nodes(), 5 * 3 * 4);
  expect_unique_nodes(m);
  EXPECT_NO_THROW(validate(m));  // checks every corner sits at X_0 + s * L, a = sx + 2sy + 4sz
  EXPECT_NEAR(m.sizes(0, 0), 0.1, 1e-15);
  EXPECT_NEAR(m.sizes(0, 1), 0.05, 1e-15);
  // A rectangular (non-cubic) brick's corner 7 is at X_0 + (Lx, Ly, Lz).
  const Eigen::Vector3d d = m.nodes.row(m.bricks(5, 7)) - m.nodes.row(m.bricks(5, 0));
  EXPECT_NEAR((d - m.sizes.row(5).transpose()).norm(), 0.0, 1e-15);
}

TEST(Geometry, LShapeCounts) {
  // Paper Fig. 11: [0,4]^2 minus [2,4]^2, height 4, 2 bricks per 4 m -> 3 columns x 2 layers.
  for (int n : {2, 4, 8}) {
    const HexMesh m = build_hex_mesh(l_shape_grid({0, 0, 0}, {4, 4, 4}, 2, 2, {n, n, n}));
    EXPECT_EQ(m.num_bricks(), 3 * (n / 2) * (n / 2) * n);
    // Nodes: (n+1)^2 footprint minus the notch's strictly-outside nodes (n/2)^2, times n+1 layers.
    EXPECT_EQ(m.num_nodes(), ((n + 1) * (n + 1) - (n / 2) * (n / 2)) * (n + 1));
    expect_unique_nodes(m);
    EXPECT_NO_THROW(validate(m));
  }
  EXPECT_THROW(l_shape_grid({0, 0, 0}, {4, 4, 4}, 2, 2, {3, 3, 3}), mssfem::InputError);
}

TEST(Geometry, ResolutionParsing) {
  EXPECT_EQ(parse_resolution("16x4x4"), (Resolution{16, 4, 4}));
  EXPECT_EQ(parse_resolution("8"), (Resolution{8, 8, 8}));
  for (const char* bad : {"0x1x1", "4x-1x2", "4x4", "axbxc", "", "4x4x4x4", "2.5x1x1"}) {
    EXPECT_THROW(parse_resolution(bad), mssfem::InputError) << bad;
  }
  try {
    parse_resolution("4x0x2");
    FAIL();
  } catch (const mssfem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("4x0x2"), std::string::npos);
  }
}

TEST(Geometry, BadSizesAreRefused) {
  EXPECT_THROW(box_grid({0, 0, 0}, {0, 1, 1}, {1, 1, 1}), mssfem::InputError);
  EXPECT_THROW(box_grid({0, 0, 0}, {1, -1, 1}, {1, 1, 1}), mssfem::InputError);
  EXPECT_THROW(box_grid({0, 0, 0}, {1, 1, 1}, {1, 0, 1}), mssfem::InputError);
  VoxelGrid g = box_grid({0, 0, 0}, {1, 1, 1}, {2, 2, 2});
  std::fill(g.on.begin(), g.on.end(), 0);
  EXPECT_THROW(build_hex_mesh(g), mssfem::InputError);
}

TEST(Geometry, VoxelMaskText) {
  // An L in one layer plus a single brick on top of the corner.
  const std::string text =
      "% a small mask\n3 2 2 1 1 0.5\n"
      "111\n100\n"
      "...\n#..\n";
  const VoxelGrid g = parse_voxel_mask(text, "inline");
  EXPECT_EQ(g.count(), 5);
  const HexMesh m = build_hex_mesh(g);
  EXPECT_EQ(m.num_bricks(), 5);
  // Layer 0: 3x2 footprint L with 4 bricks -> 10 nodes per level (12 minus the 2 nodes only
  // the missing bricks touch); brick (0,1,1) adds its 4 top nodes.
  EXPECT_EQ(m.num_nodes(), 10 * 2 + 4);
  expect_unique_nodes(m);
  EXPECT_NO_THROW(validate(m));
  EXPECT_THROW(parse_voxel_mask("2 1 1 1 1 1\n00\n", "empty"), mssfem::InputError);
  EXPECT_THROW(parse_voxel_mask("2 1 1 1 1 1\n0\n", "short"), mssfem::InputError);
  EXPECT_THROW(parse_voxel_mask("2 1 1 1 1 1\n011\n", "long"), mssfem::InputError);
  EXPECT_THROW(parse_voxel_mask("2 1 1 1 0 1\n11\n", "zero size"), mssfem::InputError);
  EXPECT_THROW(parse_voxel_mask("2 1\n11\n", "header"), mssfem::InputError);
  EXPECT_THROW(parse_voxel_mask("2 1 1 1 1 1\n1x\n", "char"), mssfem::InputError);
  EXPECT_THROW(read_voxel_mask("/nonexistent/mask.txt"), mssfem::InputError);
}

TEST(Geometry, ValidateRejectsInvertedBrick) {
  HexMesh m = build_hex_mesh(box_grid({0, 0, 0}, {1, 1, 1}, {1, 1, 1}));
  std::swap(m.bricks(0, 0), m.bricks(0, 1));  // mirrored: inverted brick
  EXPECT_THROW(validate(m), mssfem::InputError);
  HexMesh z = build_hex_mesh(box_grid({0, 0, 0}, {1, 1, 1}, {1, 1, 1}));
  z.sizes(0, 2) = 0.0;
  try {
    validate(z);
    FAIL();
  } catch (const mssfem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 0"), std::string::npos) << e.what();
  }
}
