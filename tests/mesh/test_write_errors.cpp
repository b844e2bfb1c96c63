// Write errors: every writer of result files fails loudly when the filesystem refuses its bytes
// (a full disk), and leaves neither a truncated file under the final name nor its temporary.
// The failure is real, not simulated: a child process writes under a file-size limit
// (RLIMIT_FSIZE, SIGXFSZ ignored, so write(2) returns EFBIG as it returns ENOSPC on a full disk).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "mssfem/mesh/atomic_file.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/skin.hpp"
#include "mssfem/mesh/vtk_io.hpp"

namespace fs = std::filesystem;
using namespace mssfem;

namespace {

constexpr rlim_t kLimit = 16384;  // bytes; every file written below is larger

/// Runs write(path) in a child under the file-size limit. The child's exit status: 0 if the
/// writer threw and nothing is left in the folder, 1 if it returned normally, 2 if it threw but
/// left a file behind, 3 for anything else.
int write_under_limit(const fs::path& dir, const std::function<void(const std::string&)>& write) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{kLimit, kLimit};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      write((dir / "result.out").string());
    } catch (const std::exception&) {
      ::_exit(fs::is_empty(dir) ? 0 : 2);
    } catch (...) {
      ::_exit(3);
    }
    ::_exit(1);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 100 + WTERMSIG(status);
}

mesh::HexMesh big_mesh() {  // 16^3 bricks: about 200 kB of VTU
  return mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {1, 1, 1}, {16, 16, 16}));
}

}  // namespace

TEST(WriteErrors, AStreamWriterThatHitsTheLimitLeavesNoFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("mssfem_write_errors_" + std::to_string(::getpid()));
  EXPECT_EQ(write_under_limit(dir,
                              [](const std::string& p) {
                                write_atomically(p, [](std::ostream& o) {
                                  for (int i = 0; i < 10000; ++i) o << i << ",0.123456789\n";
                                });
                              }),
            0);
  // Below the limit the same writer succeeds (the limit, not the writer, is what fails above).
  EXPECT_EQ(write_under_limit(dir,
                              [](const std::string& p) {
                                write_atomically(p, [](std::ostream& o) { o << "small\n"; });
                              }),
            1);
  fs::remove_all(dir);
}

TEST(WriteErrors, VtkWritersThatHitTheLimitLeaveNoFile) {
  const fs::path dir =
      fs::temp_directory_path() / ("mssfem_write_errors_vtk_" + std::to_string(::getpid()));
  const mesh::HexMesh m = big_mesh();
  EXPECT_EQ(
      write_under_limit(dir, [&](const std::string& p) { mesh::write_vtu(p + ".vtu", m, {}); }), 0);
  mesh::TriangleSurface s;
  s.vertices = m.nodes;
  s.triangles.resize(m.num_bricks(), 3);
  for (int b = 0; b < m.num_bricks(); ++b)
    s.triangles.row(b) << static_cast<int>(m.bricks(b, 0)), static_cast<int>(m.bricks(b, 1)),
        static_cast<int>(m.bricks(b, 2));
  EXPECT_EQ(
      write_under_limit(dir, [&](const std::string& p) { mesh::write_vtp(p + ".vtp", s, {}); }), 0);
  fs::remove_all(dir);
}
