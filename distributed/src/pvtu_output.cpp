// VTK's parallel format for the distributed solution (pvtu_output.hpp), with deal.II's DataOut.
#include "pvtu_output.hpp"

#include <deal.II/base/mpi.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_out.h>

#include <exception>
#include <fstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::distributed {

using namespace dealii;
constexpr int dim = 3;

std::vector<std::string> write_pvtu(const DoFHandler<dim>& dofs,
                                    const TrilinosWrappers::MPI::Vector& u_ghost,
                                    std::string directory, std::string name, MPI_Comm comm) {
  directory = Utilities::MPI::broadcast(comm, directory, 0);
  name = Utilities::MPI::broadcast(comm, name, 0);
  const unsigned rank = Utilities::MPI::this_mpi_process(comm),
                 ranks = Utilities::MPI::n_mpi_processes(comm);
  const auto& tria = dofs.get_triangulation();
  DataOut<dim> out;
  out.attach_dof_handler(dofs);
  out.add_data_vector(u_ghost, std::vector<std::string>(dim, "displacement"),
                      DataOut<dim>::type_dof_data,
                      std::vector<DataComponentInterpretation::DataComponentInterpretation>(
                          dim, DataComponentInterpretation::component_is_part_of_vector));
  dealii::Vector<float> rank_of_cell(tria.n_active_cells());
  for (const auto& cell : tria.active_cell_iterators())
    if (cell->is_locally_owned())
      rank_of_cell[cell->active_cell_index()] = static_cast<float>(rank);
  out.add_data_vector(rank_of_cell, "rank");
  out.build_patches();
  std::vector<std::string> files{name + ".pvtu"};
  for (unsigned r = 0; r < ranks; ++r) files.push_back(name + "." + std::to_string(r) + ".vtu");
  const auto write = [&](const std::string& file, const auto& body) {
    std::ofstream f(directory + "/" + file);
    body(f);
    f.close();
    if (!f) throw SolverError("distributed MSS: cannot write " + directory + "/" + file);
  };
  int failed = 0;
  try {
    write(files[rank + 1], [&](std::ofstream& f) { out.write_vtu(f); });
    if (rank == 0)
      write(files[0], [&](std::ofstream& f) {
        out.write_pvtu_record(f, std::vector<std::string>(files.begin() + 1, files.end()));
      });
  } catch (const std::exception&) {  // ours or DataOut's: no rank may be left in the reduction
    failed = 1;
  }
  // Every piece is complete (or reported) before any rank goes on.
  if (Utilities::MPI::max(failed, comm))
    throw SolverError("distributed MSS: cannot write the .pvtu output in " + directory);
  return files;
}

}  // namespace mssfem::distributed
