// mssfem: one executable for every study (the command line is cli/src/cli.cpp).
#include "mssfem/cli/cli.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"

int main(int argc, char** argv) {
  // MPI (p4est, Trilinos) set up and torn down here, before static destructors run.
  mssfem::fem_reference::MpiSession mpi(argc, argv);
  return mssfem::cli::cli_main(argc, argv);
}
