// `mssfem run` on a mesh-file geometry: the same boxes as a box geometry and as mesh files give
// the same per-node results; a set name missing from a file is refused with the file's sets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

#include "../mesh/mesh_files.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "test_util.hpp"

namespace {

namespace mt = mssfem::mesh::test;
using mssfem::mesh::box_grid;
using mssfem::mesh::build_hex_mesh;
using mssfem::mesh::faces_on_plane;
using mssfem::mesh::HexMesh;
using mssfem::mesh::Resolution;

struct CliResult {
  int status;
  std::string err;
};

CliResult run_mssfem(const std::string& args, const std::string& dir) {
  const std::string err_file = dir + "/stderr.txt";
  const std::string cmd = std::string(MSSFEM_EXE) + " " + args + " 2> " + err_file + " > /dev/null";
  const int rc = std::system(cmd.c_str());
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, test_util::slurp(err_file)};
}

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << text;
  return p;
}

/// The box [0, 0.5] x [0, 0.125] x [0, 0.125] at res, with its faces x = 0 (id 1) and x = 0.5
/// (id 2). Dyadic lengths: the brick sizes the reader takes from the corners (x7 - x0) are then
/// exactly the box geometry's (L / n). Otherwise they differ by an ulp, which this slender beam's
/// conditioning amplifies to ~2e-11 of max |u| (baudet at 8x1x1).
HexMesh beam(const Resolution& res, std::vector<mt::TaggedFace>& quads) {
  const HexMesh m = build_hex_mesh(box_grid({0, 0, 0}, {0.5, 0.125, 0.125}, res));
  quads = mt::tagged(faces_on_plane(m, 0, 0.0), 1);
  for (const auto& f : mt::tagged(faces_on_plane(m, 0, 0.5), 2)) quads.push_back(f);
  return m;
}

}  // namespace

TEST(MeshFileStudy, MatchesTheBoxGeometry) {
  // The same boxes as a box geometry and as mesh files (.msh; a .vtk with unnamed sets is
  // refused first), clamped at x = 0 and loaded at x = 0.5: the same per-node results.
  const std::string dir = test_util::fresh_dir("cli_mesh_file");
  const std::string common =
      "  set Models = baudet, fem-q1\n  set Large load variant = false\nend\n"
      "subsection Reference\n  set Tolerance = 0.01\nend\n"
      "subsection Loads\n  set Traction resultant = tip: 0, 0, -2e-6\nend\n";
  std::vector<mt::TaggedFace> q4, q8;
  const HexMesh m4 = beam({4, 1, 1}, q4), m8 = beam({8, 1, 1}, q8);
  mt::write_msh22(dir + "/box4.msh", m4, q4, {{1, "base"}, {2, "tip"}});
  mt::write_legacy_vtk(dir + "/box8.vtk", m8, q8);  // sets "1" and "2"
  mt::write_msh22(dir + "/box8.msh", m8, q8, {{1, "base"}, {2, "tip"}});
  const std::string box = write_file(
      dir, "box.prm",
      "subsection Study\n  set Name = box\n  set Resolutions = 4x1x1, 8x1x1\n" + common +
          "subsection Geometry\n  set Upper corner = 0.5, 0.125, 0.125\nend\n"
          "subsection Boundary\n  set Sets = base: x=0; tip: x=0.5\n  set Clamped = base\nend\n");
  const std::string file =
      write_file(dir, "file.prm",
                 "subsection Study\n  set Name = file\n" + common +
                     "subsection Geometry\n  set Type = mesh-file\n  set Mesh files = " + dir +
                     "/box4.msh, " + dir +
                     "/box8.vtk\nend\n"
                     "subsection Boundary\n  set Sets =\n  set Clamped = base\nend\n");
  // box8.vtk names its sets "1" and "2": only box4.msh has 'base' and 'tip'.
  CliResult r = run_mssfem("run " + file + " --out " + dir + "/out --quiet", dir);
  ASSERT_NE(r.status, 0);
  EXPECT_NE(r.err.find("set 'base' is not a set of mesh file '" + dir + "/box8.vtk'"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("(defined: '1', '2')"), std::string::npos) << r.err;
  // With box8.msh, whose sets are named.
  std::ofstream(file) << "subsection Study\n  set Name = file\n" + common +
                             "subsection Geometry\n  set Type = mesh-file\n  set Mesh files = " +
                             dir + "/box4.msh, " + dir +
                             "/box8.msh\nend\n"
                             "subsection Boundary\n  set Sets =\n  set Clamped = base\nend\n";
  r = run_mssfem("run " + box + " --out " + dir + "/out --quiet", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  r = run_mssfem("run " + file + " --out " + dir + "/out --quiet", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  for (const std::string model : {"baudet", "fem-q1"})
    for (const auto& [res, label] : {std::pair{"4x1x1", "box4"}, {"8x1x1", "box8"}}) {
      const auto a = test_util::read_csv(dir + "/out/box_" + model + "_" + res + ".csv");
      const auto b = test_util::read_csv(dir + "/out/file_" + model + "_" + label + ".csv");
      ASSERT_EQ(a.rows.size(), b.rows.size()) << model << " " << res;
      ASSERT_GT(a.rows.size(), 0u);
      double umax = 0;
      for (size_t i = 0; i < a.rows.size(); ++i)
        for (const char* c : {"ux", "uy", "uz"}) umax = std::max(umax, std::abs(a.num(i, c)));
      ASSERT_GT(umax, 0);
      for (size_t i = 0; i < a.rows.size(); ++i)
        for (const auto& c : a.header) {
          const double scale = c[0] == 'u' ? umax : 1.0;
          EXPECT_LE(std::abs(a.num(i, c) - b.num(i, c)), 1e-12 * scale)
              << model << " " << res << " node " << i << " " << c;
        }
    }
}
