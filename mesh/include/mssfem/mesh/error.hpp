#pragma once
// Errors for bad input: the message names the input and the limit it violates.
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace mssfem {

/// Thrown when user input (a parameter, a mesh, a file) is invalid. Drivers catch it, print
/// `what()` and exit non-zero before writing any result.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Thrown when a solver fails (divergence, NaN, singular system) instead of returning garbage.
class SolverError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A count computed from real inputs (time steps = duration / dt, frames, cells), rounded up
/// (ceil(x - 1e-9), at least 1), range-checked before the integer cast: InputError
/// "<what> = <x>: ..." unless x is finite and the count is at most `limit`. `what` names the
/// inputs it came from, e.g. "End time / Time step".
inline int checked_count(double x, const std::string& what,
                         long long limit = std::numeric_limits<int>::max() - 1) {
  const double c = std::ceil(x - 1e-9);
  if (!std::isfinite(x) || !(c <= static_cast<double>(limit))) {
    std::ostringstream m;
    m << what << " = " << x << ": must give a finite count of at most " << limit;
    throw InputError(m.str());
  }
  return c < 1 ? 1 : static_cast<int>(c);
}

}  // namespace mssfem
