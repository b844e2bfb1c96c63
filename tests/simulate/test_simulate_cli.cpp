// `mssfem simulate`: bad input is refused with a message naming it, exit status 2 and no output;
// a small run writes the series, the frames and the contact sheet; a run killed while it renders
// leaves no helper running.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "mssfem/experiments/results/progress.hpp"
#include "mssfem/experiments/drivers/simulate.hpp"
#include "mssfem/mesh/error.hpp"
#include "sim_test_util.hpp"

using namespace mssfem;
namespace fs = std::filesystem;

namespace {
struct ExeRun {
  int status;
  std::string err;
};

ExeRun mssfem_exe(const std::string& args, const std::string& dir) {
  const std::string err_file = dir + "/stderr.txt";
  const std::string cmd = std::string(MSSFEM_EXE) + " " + args + " 2> " + err_file + " > /dev/null";
  const int rc = std::system(cmd.c_str());
  std::ifstream f(err_file);
  std::stringstream ss;
  ss << f.rdbuf();
  fs::remove(err_file);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, ss.str()};
}

std::string write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string p = dir + "/" + name;
  std::ofstream(p) << text;
  return p;
}

std::string prm(const std::string& surface, const std::string& extra_geometry = "",
                const std::string& boundary = "") {
  return "subsection Simulation\n  set Name = t\nend\n"
         "subsection Geometry\n  set Surface file = " + surface + "\n  set Brick size = 0.1\n" +
         extra_geometry + "end\n"
         "subsection Boundary\n  set Fixed boxes = 0, 0, 0 : 0.01, 1, 1\n"
         "  set Dragged boxes = 0.99, 0, 0 : 1, 1, 1\n" + boundary + "end\n"
         "subsection Time\n  set End time = 0.1\n  set Time step = 0.05\nend\n"
         "subsection Output\n  set Render = false\n  set Frames = 2\nend\n";
}
}  // namespace

TEST(SimulateCli, BadInputIsRefusedWithoutOutput) {
  const std::string dir = sim_test::fresh_dir("cli");
  mesh::write_stl(dir + "/bar.stl", sim_test::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.3, 0.3)));
  // A single open patch (a planar quad tilted so that its bounding box is not flat): it
  // encloses nothing (|winding number| < 1/2 everywhere).
  mesh::TriangleSurface patch;
  patch.vertices.resize(4, 3);
  patch.vertices << 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, -1;
  patch.triangles.resize(2, 3);
  patch.triangles << 0, 1, 2, 0, 3, 1;
  mesh::write_stl(dir + "/patch.stl", patch);
  write(dir, "garbage.off", "OFF\n3 1\nthis is not a mesh\n");
  const struct {
    std::string name, text, needle;
  } cases[] = {
      {"patch.prm", prm(dir + "/patch.stl"), "patch.stl"},
      {"unreadable.prm", prm(dir + "/garbage.off"), "garbage.off"},
      {"missing.prm", prm(dir + "/nothing.off"), "nothing.off"},
      {"nodrag.prm", prm(dir + "/bar.stl", "", "  set Dragged boxes = 2, 2, 2 : 3, 3, 3\n"), "Dragged box"},
      {"toolarge.prm", prm(dir + "/bar.stl", "  set Brick size = 0.5\n"), "larger than the shape"},
      {"unknown.prm", prm(dir + "/bar.stl", "  set Brick sise = 0.5\n"), "Brick sise"},
      {"badbox.prm", prm(dir + "/bar.stl", "", "  set Fixed boxes = 0, 0 : 1, 1, 1\n"), "Fixed boxes"},
      {"overlap.prm", prm(dir + "/bar.stl", "", "  set Fixed boxes = 0, 0, 0 : 1, 1, 1\n"), "both fixed and dragged"},
  };
  experiments::set_progress_quiet(true);
  bool first = true;
  for (const auto& c : cases) {
    const std::string p = write(dir, c.name, c.text);
    const std::string out = dir + "/out_" + c.name;
    if (first || c.name == "unreadable.prm") {
      // Through the executable: exit status 2 and the message on stderr (each start costs ~2 s).
      const ExeRun r = mssfem_exe("simulate " + p + " --out " + out, dir);
      EXPECT_EQ(r.status, 2) << c.name << ": " << r.err;
      EXPECT_NE(r.err.find(c.needle), std::string::npos) << c.name << ": " << r.err;
      first = false;
    } else {
      // Through the library: the same code path as the executable's simulate command.
      try {
        experiments::run_simulation(experiments::read_simulate_parameters(p), out);
        ADD_FAILURE() << c.name << ": no error";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find(c.needle), std::string::npos) << c.name << ": " << e.what();
      }
    }
    EXPECT_FALSE(fs::exists(out)) << c.name;
  }
  const ExeRun none = mssfem_exe("simulate " + dir + "/no_such.prm --out " + dir + "/o", dir);
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.err.find("no_such.prm"), std::string::npos) << none.err;
}

TEST(SimulateCli, LibraryErrorsNameTheInput) {
  experiments::set_progress_quiet(true);
  const std::string dir = sim_test::fresh_dir("lib");
  experiments::SimulateSpec s;
  s.name = "x";
  s.render = false;
  s.surface_file = dir + "/absent.ply";
  s.dragged = {experiments::NodeBox{}};
  try {
    experiments::run_simulation(s, dir + "/out");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("absent.ply"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(SimulateCli, SmallRunWritesSeriesFramesAndSheet) {
  const std::string dir = sim_test::fresh_dir("run");
  mesh::write_stl(dir + "/ball.stl", sim_test::sphere(0.5, 12, 24));
  std::string text = prm(dir + "/ball.stl", "", "  set Drag = 0.2, 0, 0\n");
  std::string why;
  const bool can_render = experiments::rendering_available(&why);
  if (can_render) {
    const auto pos = text.find("  set Render = false\n");
    text.replace(pos, 21, "  set Render = true\n  set Image size = 160, 120\n  set Contact sheet frames = 2\n");
  }
  const std::string p = write(dir, "ball.prm", text);
  const ExeRun r = mssfem_exe("simulate " + p + " --out " + dir + "/out", dir);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("steps/s"), std::string::npos) << r.err;
  const fs::path o = fs::path(dir) / "out" / "t";
  EXPECT_TRUE(fs::exists(o / "bricks.pvd"));
  EXPECT_TRUE(fs::exists(o / "skin.pvd"));
  EXPECT_TRUE(fs::exists(o / "series" / "bricks_0001.vtu"));
  EXPECT_TRUE(fs::exists(o / "series" / "skin_0001.vtp"));
  EXPECT_TRUE(fs::exists(o / "t.json"));
  EXPECT_TRUE(fs::exists(o / "t_energy.csv"));
  if (can_render) {
    EXPECT_TRUE(fs::exists(o / "frames" / "frame_0000.png"));
    EXPECT_TRUE(fs::exists(o / "frames" / "frame_0001.png"));
    EXPECT_TRUE(fs::exists(o / "t_contact_sheet.png"));
    EXPECT_GT(fs::file_size(o / "t_contact_sheet.png"), 1000u);
  } else {
    std::printf("rendering skipped: %s\n", why.c_str());
  }
}

TEST(SimulateCli, TheModelAndItsOptionsComeFromTheFileOrTheCommandLine) {
  // Simulation/Model and the Material section's model options select what is set in motion; the
  // command line's --model and option flags override them; the record names what ran.
  const std::string dir = sim_test::fresh_dir("model");
  mesh::write_stl(dir + "/bar.stl", sim_test::box(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0.3, 0.3)));
  std::string text = prm(dir + "/bar.stl", "", "  set Drag = 0.05, 0, 0\n");
  text.replace(text.find("  set Name = t\n"), 15, "  set Name = t\n  set Model = vangelder\n");
  text += "subsection Material\n  set Tetrahedra per brick = 5\nend\n";
  const std::string p = write(dir, "vg.prm", text);
  const auto record = [&](const std::string& out) {
    std::ifstream f(fs::path(out) / "t" / "t.json");
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
  };
  const ExeRun from_file = mssfem_exe("simulate " + p + " --quiet --out " + dir + "/a", dir);
  ASSERT_EQ(from_file.status, 0) << from_file.err;
  const std::string a = record(dir + "/a");
  EXPECT_NE(a.find("\"model\": \"vangelder\""), std::string::npos) << a;
  EXPECT_NE(a.find("\"tets_per_brick\": 5"), std::string::npos) << a;
  const ExeRun from_cli = mssfem_exe(
      "simulate " + p + " --quiet --model baudet --corrective none --out " + dir + "/b", dir);
  ASSERT_EQ(from_cli.status, 0) << from_cli.err;
  const std::string b = record(dir + "/b");
  EXPECT_NE(b.find("\"model\": \"baudet\""), std::string::npos) << b;
  EXPECT_NE(b.find("\"corrective\": \"none\""), std::string::npos) << b;
  // A model option outside its range is refused by name, and nothing is written.
  const ExeRun bad = mssfem_exe(
      "simulate " + p + " --quiet --tets-per-brick 7 --out " + dir + "/c", dir);
  EXPECT_EQ(bad.status, 2) << bad.err;
  EXPECT_NE(bad.err.find("tets-per-brick"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir + "/c/t"));
}

namespace {
/// The processes whose session is `sid` (field 6 of /proc/<pid>/stat), other than zombies.
std::vector<int> session_members(int sid) {
  std::vector<int> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream f(e.path() / "stat");
    std::string stat;
    std::getline(f, stat);
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string state;
    int ppid = 0, pgrp = 0, session = 0;
    rest >> state >> ppid >> pgrp >> session;
    if (session == sid && state != "Z") out.push_back(std::stoi(name));
  }
  return out;
}
}  // namespace

TEST(SimulateCli, KilledWhileRenderingLeavesNoHelperRunning) {
  // SIGTERM to a rendering run (no DISPLAY: it starts its own Xvfb) while it renders: the Xvfb
  // it started must not outlive it. The run is its own session, so its helpers are found by
  // session id even after they are reparented.
  std::string why;
  if (!experiments::rendering_available(&why)) GTEST_SKIP() << why;
  const std::string dir = sim_test::fresh_dir("kill");
  mesh::write_stl(dir + "/ball.stl", sim_test::sphere(0.5, 12, 24));
  std::string text = prm(dir + "/ball.stl", "", "  set Drag = 0.2, 0, 0\n");
  text.replace(text.find("  set Render = false\n  set Frames = 2\n"), 37,
               "  set Render = true\n  set Frames = 80\n  set Image size = 640, 480\n");
  text.replace(text.find("  set End time = 0.1\n"), 21, "  set End time = 4\n");
  const std::string p = write(dir, "ball.prm", text);
  const std::string exe = MSSFEM_EXE, out = dir + "/out";
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::setsid();
    ::unsetenv("DISPLAY");
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execl(exe.c_str(), exe.c_str(), "simulate", p.c_str(), "--out", out.c_str(), "--quiet",
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Wait (up to 60 s) until the run renders (its first frame is written, so its Xvfb is up and
  // connected) and its session holds a process other than the run: the Xvfb.
  const fs::path frames = fs::path(out) / ".staging-simulate" / "t" / "frames";
  bool helper = false;
  for (int i = 0; i < 6000 && !helper; ++i) {
    std::error_code ec;
    const bool rendering = fs::exists(frames, ec) && !fs::is_empty(frames, ec);
    for (int q : session_members(pid)) helper = helper || (rendering && q != pid);
    if (!helper) ::usleep(10000);
  }
  ASSERT_TRUE(helper) << "the run started no helper process";
  ::kill(pid, SIGTERM);
  int status = 0;
  ::waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFSIGNALED(status)) << "the run ended before the signal";
  std::vector<int> left = session_members(pid);
  for (int i = 0; i < 500 && !left.empty(); ++i) {  // up to 5 s for the helpers to exit
    ::usleep(10000);
    left = session_members(pid);
  }
  EXPECT_TRUE(left.empty()) << left.size() << " helper process(es) still running, first pid "
                            << (left.empty() ? 0 : left.front());
  for (int q : left) ::kill(q, SIGKILL);
}
