#include "mssfem/experiments/results/progress.hpp"

#include <unistd.h>

#include <cstdio>

namespace mssfem::experiments {
namespace {
bool g_quiet = false;
}

void set_progress_quiet(bool quiet) { g_quiet = quiet; }

Progress::Progress(std::string label, int total)
    : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() {
  if (tty_ && !g_quiet && done_ > 0) std::fputc('\n', stderr);
}

void Progress::step(const std::string& what) {
  ++done_;
  if (g_quiet) return;
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) {
    const int width = 30;
    const int filled = total_ > 0 ? width * done_ / total_ : width;
    std::string bar(static_cast<size_t>(filled), '#');
    bar.resize(static_cast<size_t>(width), '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %d/%d %.1fs %s", label_.c_str(), bar.c_str(), done_,
                 total_, s, what.c_str());
  } else {
    std::fprintf(stderr, "%s %d/%d %.1fs %s\n", label_.c_str(), done_, total_, s, what.c_str());
  }
  std::fflush(stderr);
}

void Progress::note(const std::string& what) {
  if (g_quiet) return;
  if (tty_) std::fprintf(stderr, "\r\033[K");
  std::fprintf(stderr, "%s: %s\n", label_.c_str(), what.c_str());
  std::fflush(stderr);
}

}  // namespace mssfem::experiments
