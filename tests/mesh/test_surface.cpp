#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/surface.hpp"
#include "shapes.hpp"

using namespace mssfem::mesh;

namespace {
using test::icosphere;  // shapes.hpp

std::string temp_path(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("mssfem_test_" + name)).string();
}
}  // namespace

TEST(Surface, WindingNumberOfClosedSphere) {
  const TriangleSurface s = icosphere(1.0, 3);
  EXPECT_NEAR(winding_number(s, {0.1, 0.2, -0.3}), 1.0, 1e-10);
  EXPECT_NEAR(winding_number(s, {1.5, 0.0, 0.2}), 0.0, 1e-10);
  const SurfaceReport r = analyse(s);
  EXPECT_EQ(r.boundary_edges, 0);
  EXPECT_EQ(r.nonmanifold_edges, 0);
  EXPECT_EQ(r.components, 1);
}

TEST(Surface, VoxelizedSphereVolumeFromStl) {
  // Written and read back through the STL reader.
  const double R = 0.05;
  const std::string path = temp_path("sphere.stl");
  write_stl(path, icosphere(R, 4));
  const TriangleSurface s = read_surface(path);
  EXPECT_EQ(s.triangles.rows(), 20 * 256);
  SurfaceReport rep;
  const double h = R / 10.0;
  const VoxelGrid g = voxelize(s, Eigen::Vector3d::Constant(h), &rep);
  const HexMesh m = build_hex_mesh(g);
  EXPECT_NO_THROW(validate(m));
  const double enclosed = rep.enclosed_volume;  // polyhedron volume, slightly below 4/3 pi R^3
  EXPECT_NEAR(enclosed / (4.0 / 3.0 * M_PI * R * R * R), 1.0, 0.01);
  // Bricks inside ~ volume / brick volume: the centre rule has O(h/R) boundary error, here < 3 %.
  EXPECT_NEAR(m.num_bricks() * h * h * h / enclosed, 1.0, 0.03);
  std::filesystem::remove(path);
}

// A binary STL of `s` (80-byte header, count, 50 bytes per triangle), with `extra` trailing
// bytes and, if nan_triangle >= 0, a NaN for that triangle's second vertex's y.
void write_binary_stl(const std::string& path, const TriangleSurface& s, int extra = 0,
                      int nan_triangle = -1) {
  std::ofstream f(path, std::ios::binary);
  const std::string header(80, ' ');
  f.write(header.data(), 80);
  const auto n = static_cast<uint32_t>(s.triangles.rows());
  f.write(reinterpret_cast<const char*>(&n), 4);
  for (int t = 0; t < s.triangles.rows(); ++t) {
    float v[12] = {};
    for (int k = 0; k < 3; ++k)
      for (int d = 0; d < 3; ++d) v[3 + 3 * k + d] = static_cast<float>(s.vertices(s.triangles(t, k), d));
    if (t == nan_triangle) v[3 + 3 + 1] = std::numeric_limits<float>::quiet_NaN();
    f.write(reinterpret_cast<const char*>(v), sizeof v);
    f.write("\0\0", 2);
  }
  f.write(std::string(static_cast<size_t>(extra), '\0').data(), extra);
}

TEST(Surface, BinaryStlIsReadWhole) {
  const TriangleSurface sphere = icosphere(1.0, 2);
  const std::string path = temp_path("binary.stl");
  write_binary_stl(path, sphere);
  const TriangleSurface s = read_surface(path);
  EXPECT_EQ(s.triangles.rows(), sphere.triangles.rows());
  EXPECT_EQ(s.vertices.rows(), sphere.vertices.rows());  // shared corners merged, none lost
  EXPECT_EQ(analyse(s).boundary_edges, 0);
  // More triangles than the header announces, or a NaN coordinate: refused, naming the file.
  write_binary_stl(path, sphere, 50);
  EXPECT_THROW(read_surface(path), mssfem::InputError);
  write_binary_stl(path, sphere, 0, 7);
  try {
    read_surface(path);
    ADD_FAILURE() << "a NaN vertex was accepted";
  } catch (const mssfem::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 7 vertex 1 has a non-finite"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(path);
}

TEST(Surface, HolesAreToleratedAndReported) {
  TriangleSurface s = icosphere(1.0, 3);
  // Punch a hole: drop 6 triangles.
  s.triangles.conservativeResize(s.triangles.rows() - 6, 3);
  SurfaceReport rep;
  const HexMesh m = build_hex_mesh(voxelize(s, Eigen::Vector3d::Constant(0.1), &rep));
  EXPECT_GT(rep.boundary_edges, 0);
  const HexMesh closed = build_hex_mesh(voxelize(icosphere(1.0, 3), Eigen::Vector3d::Constant(0.1)));
  EXPECT_NEAR(static_cast<double>(m.num_bricks()) / closed.num_bricks(), 1.0, 0.02);
}

TEST(Surface, OffObjAndBadFiles) {
  const std::string off = temp_path("tet.off");
  {
    std::ofstream f(off);
    f << "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
  }
  const TriangleSurface tet = read_surface(off);
  EXPECT_EQ(tet.vertices.rows(), 4);
  EXPECT_EQ(tet.triangles.rows(), 4);
  EXPECT_NEAR(analyse(tet).enclosed_volume, 1.0 / 6.0, 1e-15);
  const std::string obj = temp_path("quad.obj");
  {
    std::ofstream f(obj);  // a single open square patch: encloses nothing
    f << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
  }
  const TriangleSurface patch = read_surface(obj);
  EXPECT_EQ(patch.triangles.rows(), 2);
  EXPECT_THROW(voxelize(patch, Eigen::Vector3d::Constant(0.1)), mssfem::InputError);
  // Brick size larger than the shape.
  EXPECT_THROW(voxelize(tet, Eigen::Vector3d::Constant(5.0)), mssfem::InputError);
  const std::string garbage = temp_path("garbage.stl");
  {
    std::ofstream f(garbage, std::ios::binary);
    f << "solid x\nthis is not an stl\n";
  }
  EXPECT_THROW(read_surface(garbage), mssfem::InputError);
  const std::string empty = temp_path("empty.off");
  { std::ofstream f(empty); }
  EXPECT_THROW(read_surface(empty), mssfem::InputError);
  EXPECT_THROW(read_surface(temp_path("missing.ply")), mssfem::InputError);
  EXPECT_THROW(read_surface(off + ".txt"), mssfem::InputError);
  for (const auto& p : {off, obj, garbage, empty}) std::filesystem::remove(p);
}
