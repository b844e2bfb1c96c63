#pragma once
// The mssfem command line as a function, so that the executable and the Python module run
// exactly the same code (same files, same numbers).

namespace mssfem::cli {

/// Parses argv (argv[0] is the program name) and runs the command. Returns the exit status:
/// 0 success, 2 input error, 3 solver error, 1 other error; CLI11's status for --help and
/// malformed options. Messages go to stderr. The caller owns MPI (fem_reference::MpiSession).
int cli_main(int argc, const char* const* argv);

}  // namespace mssfem::cli
