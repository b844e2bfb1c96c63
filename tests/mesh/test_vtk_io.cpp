#include <gtest/gtest.h>

#include <filesystem>

#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/vtk_io.hpp"

using namespace mssfem::mesh;

TEST(VtkIo, VtuRoundTrip) {
  const HexMesh m = build_hex_mesh(l_shape_grid({0, 0, 0}, {4, 4, 4}, 2, 2, {4, 4, 2}));
  Eigen::MatrixXd u(m.num_nodes(), 3);
  for (int i = 0; i < m.num_nodes(); ++i)
    u.row(i) << std::sin(m.nodes(i, 0)), m.nodes(i, 1) * m.nodes(i, 2), 1e-300 * i;
  Eigen::MatrixXd err = u.rowwise().norm();
  Eigen::MatrixXd id(m.num_bricks(), 1);
  for (int b = 0; b < m.num_bricks(); ++b) id(b, 0) = b;
  const auto dir = std::filesystem::temp_directory_path() / "mssfem_vtk_test";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "l.vtu").string();
  write_vtu(path, m, {{"displacement", u}, {"error", err}}, {{"brick", id}});
  const VtuData d = read_vtu(path);
  EXPECT_EQ(d.points, m.nodes);  // binary appended data: bitwise identical
  EXPECT_EQ(d.cells, m.bricks.cast<int>());
  ASSERT_EQ(d.point_fields.count("displacement"), 1u);
  EXPECT_EQ(d.point_fields.at("displacement"), u);
  EXPECT_EQ(d.point_fields.at("error"), err);
  EXPECT_EQ(d.cell_fields.at("brick"), id);
  // No temporary left beside the result.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file();
  EXPECT_EQ(files, 1);
  write_pvd((dir / "series.pvd").string(), {{0.0, "l.vtu"}, {0.5, "l.vtu"}});
  EXPECT_TRUE(std::filesystem::exists(dir / "series.pvd"));
  std::filesystem::remove_all(dir);
}
