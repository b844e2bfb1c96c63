#pragma once
// Progress on stderr: a redrawn bar when stderr is a terminal, one line per step otherwise.
#include <chrono>
#include <string>

namespace mssfem::experiments {

class Progress {
 public:
  Progress(std::string label, int total);
  ~Progress();
  /// Marks one more step done; `what` describes it (e.g. "baudet 8x8x24").
  void step(const std::string& what);
  /// Prints a free-form status line without counting a step.
  void note(const std::string& what);

 private:
  std::string label_;
  int total_ = 0, done_ = 0;
  bool tty_ = false;
  std::chrono::steady_clock::time_point start_;
};

/// Global quiet switch (tests, --quiet).
void set_progress_quiet(bool quiet);

}  // namespace mssfem::experiments
