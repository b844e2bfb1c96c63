#pragma once
// Errors for bad input: the message names the input and the limit it violates.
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

}  // namespace mssfem
