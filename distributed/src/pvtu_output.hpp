#pragma once
// The distributed solution as VTK's parallel format: one piece per rank and the index
// (mss_distributed.cpp's DistributedOptions::pvtu_directory and pvtu_name).
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/lac/trilinos_vector.h>
#include <mpi.h>

#include <string>
#include <vector>

namespace mssfem::distributed {

/// The displacement of the owned bricks as <name>.<rank>.vtu on every rank and the index
/// <name>.pvtu on rank 0, in rank 0's `directory`, with each brick's rank as a field. Collective;
/// SolverError on every rank if any rank cannot write. Returns the index, then the pieces.
std::vector<std::string> write_pvtu(const dealii::DoFHandler<3>& dofs,
                                    const dealii::TrilinosWrappers::MPI::Vector& u_ghost,
                                    std::string directory, std::string name, MPI_Comm comm);

}  // namespace mssfem::distributed
