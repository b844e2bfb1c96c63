// The mssfem executable refuses bad input with a message naming it, a non-zero exit and no
// result file.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "test_util.hpp"

namespace {
struct CliRun {
  int status;
  std::string err;
};

CliRun mssfem(const std::string& args, const std::string& dir) {
  const std::string err_file = dir + "/stderr.txt";
  const std::string cmd = std::string(MSSFEM_EXE) + " " + args + " 2> " + err_file + " > /dev/null";
  const int rc = std::system(cmd.c_str());
  CliRun r{WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, test_util::slurp(err_file)};
  std::filesystem::remove(err_file);
  return r;
}

/// Result files under dir (the output folder's lock file is not one).
size_t files_in(const std::string& dir) {
  size_t n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) n += e.is_regular_file() && e.path().filename() != ".mssfem.lock";
  return n;
}

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << text;
  return p;
}
}  // namespace

TEST(Cli, BadInputIsRefusedWithoutResults) {
  const std::string dir = test_util::fresh_dir("cli");
  const std::string out = dir + "/out";
  const std::string unknown_key = write_file(dir, "unknown.prm", "subsection Material\n  set Youngs modulus = 3\nend\n");
  const std::string bad_nu = write_file(dir, "nu.prm", "subsection Material\n  set Poisson's ratio = 0.5\nend\n");
  const std::string bad_set = write_file(dir, "set.prm", "subsection Boundary\n  set Clamped = bottom\nend\n");
  const std::string bad_vec = write_file(dir, "vec.prm", "subsection Geometry\n  set Upper corner = 1, 1\nend\n");
  const std::string bad_res = write_file(dir, "res.prm", "subsection Study\n  set Resolutions = 2x0x6\nend\n");
  const std::string empty_plane = write_file(dir, "plane.prm", "subsection Boundary\n  set Sets = base: z=0; top: z=7\nend\n");
  const std::string no_surface = write_file(dir, "surf.prm",
      "subsection Study\n  set Brick sizes = 0.01\nend\nsubsection Geometry\n  set Type = surface\n  set Surface file = /nonexistent.stl\nend\n");
  const std::string inverted_block = write_file(dir, "block.prm",
      "subsection Geometry\n  set Type = mapped-block\n  set Block corners = 1,0,0; 0,0,0; 0,1,0; "
      "1,1,0; 0,0,1; 1,0,1; 0,1,1; 1,1,1\nend\n");
  const std::string face_on_box = write_file(dir, "face.prm",
      "subsection Boundary\n  set Sets = base: s3=0; top: z=0.3\nend\n");
  const struct {
    std::string args, needle;
  } cases[] = {
      {"run " + inverted_block + " --out " + out, "det J"},
      {"run " + face_on_box + " --out " + out, "only a mapped-block geometry"},
      {"tensile --nu 0.5 --out " + out, "-1 < nu < 0.5"},
      {"tensile --nu -1 --out " + out, "-1 < nu < 0.5"},
      {"shear-element --E 0 --out " + out, "--E 0"},
      {"modal --E -2 --out " + out, "--E -2"},
      {"transient --nu 0.5 --out " + out, "-1 < nu < 0.5"},
      {"shear-beam --resolutions 2x2 --out " + out, "resolution '2x2'"},
      {"l-shape --resolutions 3x3x3 --out " + out, "notch"},
      {"run " + unknown_key + " --out " + out, "Youngs modulus"},
      {"run " + bad_nu + " --out " + out, "Poisson"},
      {"run " + bad_set + " --out " + out, "'bottom'"},
      {"run " + bad_vec + " --out " + out, "Upper corner"},
      {"run " + bad_res + " --out " + out, "2x0x6"},
      {"run " + empty_plane + " --out " + out, "'top' selects no face"},
      {"run " + no_surface + " --out " + out, "/nonexistent.stl"},
      {"run " + dir + "/missing.prm --out " + out, "missing.prm"},
  };
  for (const auto& c : cases) {
    std::filesystem::create_directories(out);
    const CliRun r = mssfem(c.args, dir);
    EXPECT_NE(r.status, 0) << c.args;
    EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.args << "\nstderr: " << r.err;
    EXPECT_EQ(files_in(out), 0u) << c.args << ": left a result behind";
    std::filesystem::remove_all(out);
  }
}

TEST(Cli, PrintParametersIsAnnotated) {
  const std::string dir = test_util::fresh_dir("cli_prm");
  const std::string cmd = std::string(MSSFEM_EXE) + " run --print-parameters > " + dir + "/p.prm";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string text = test_util::slurp(dir + "/p.prm");
  EXPECT_NE(text.find("subsection Material"), std::string::npos);
  EXPECT_NE(text.find("Poisson's ratio"), std::string::npos);
  EXPECT_NE(text.find("-1 < nu < 0.5"), std::string::npos);  // the documentation is printed
}

TEST(Cli, MappedBlockStudySkipsBoxBrickModels) {
  const std::string dir = test_util::fresh_dir("cli_block");
  const std::string prm = write_file(dir, "skew.prm",
      "subsection Study\n  set Name = skew\n  set Resolutions = 1x1x3, 2x2x6\n"
      "  set Large load variant = false\nend\n"
      "subsection Geometry\n  set Type = mapped-block\n  set Block corners = 0,0,0; 0.1,0,0; "
      "0,0.1,0; 0.1,0.1,0; 0.03,0,0.3; 0.13,0,0.3; 0.03,0.1,0.3; 0.13,0.1,0.3\nend\n"
      "subsection Boundary\n  set Sets = base: s3=0; top: s3=1\n  set Clamped = base\nend\n");
  const CliRun r = mssfem("run " + prm + " --out " + dir + "/out --no-node-files --quiet", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string json = test_util::slurp(dir + "/out/skew.json");
  EXPECT_NE(json.find("skipped_models (box bricks only)"), std::string::npos);
  const std::string csv = test_util::slurp(dir + "/out/skew.csv");
  EXPECT_NE(csv.find("fem-q1i,2x2x6"), std::string::npos) << csv;
  EXPECT_NE(csv.find("vangelder,2x2x6"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("baudet,"), std::string::npos) << csv;
}
