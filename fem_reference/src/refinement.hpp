#pragma once
// Internal to fem_reference (convergence.cpp): the refinement loop every converged_* runs. The
// steps are solved in order until one's answer differs from the previous step's by less than the
// tolerance, in the sense the caller gives (`change`). No deal.II here.
#include <functional>
#include <iostream>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::fem_reference::detail {

/// One refinement study. Step has degree and refinements (RefinementStep, TransientStep); Level
/// is what a step's solve returns; Row is the table's row type (has dofs and change).
template <class Step, class Level, class Row>
struct Refinement {
  std::vector<Step> steps;        ///< tried in order
  double tolerance = 0;           ///< converged: 0 <= change < tolerance (and `accept`)
  bool require_converged = true;  ///< SolverError with the table when no step converges
  /// DOF budget: a step after the first whose estimate exceeds max_dofs is skipped. Empty
  /// estimated_dofs: no budget (and on_start gets -1).
  std::function<long long(const Step&)> estimated_dofs;
  long long max_dofs = 0;
  std::string what;   ///< names the study in the error: "fem_reference: <what> not converged ..."
  std::string label;  ///< names a step in the progress line (verbose)
  bool verbose = false;  ///< progress on stderr (rank 0)

  std::function<Level(const Step&)> solve;
  /// The step's row, its change left at -1.
  std::function<Row(const Step&, const Level&)> row;
  /// The relative change of `level` from `previous`, the previous step's level.
  std::function<double(const Level& level, const Level& previous)> change;
  /// A condition on a row besides its change (the transient's truncation); may be empty.
  std::function<bool(const Row&)> accept;
  std::function<void(const Step&, long long estimated_dofs)> on_start;  ///< may be empty
  std::function<void(const Row&)> on_level;                             ///< may be empty
};

/// Checks what every study needs: a step, and a tolerance > 0 (InputError).
inline void check_refinement(size_t steps, double tolerance) {
  if (steps == 0) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(tolerance > 0)) throw InputError("fem_reference: convergence tolerance must be > 0");
}

/// Runs the study into `ref` (fields table, converged, final_change, table_text()); the last
/// level solved goes to store(ref, level). Throws SolverError when not converged and required.
template <class Result, class Step, class Level, class Row, class Store>
void refine(const Refinement<Step, Level, Row>& r, Result& ref, Store store) {
  std::optional<Level> last;
  for (const Step& step : r.steps) {
    const long long estimate = r.estimated_dofs ? r.estimated_dofs(step) : -1;
    if (r.estimated_dofs && !ref.table.empty() && estimate > r.max_dofs) continue;
    if (r.on_start) r.on_start(step, estimate);
    Level level = r.solve(step);
    Row row = r.row(step, level);
    if (last) {
      row.change = r.change(level, *last);
      ref.final_change = row.change;
    }
    last = std::move(level);
    ref.table.push_back(row);
    if (r.on_level) r.on_level(row);
    if (r.verbose && mpi_rank() == 0)
      std::cerr << "fem_reference: " << r.label << " Q" << step.degree << " r" << step.refinements
                << ": " << row.dofs << " DOFs, change " << row.change << "\n";
    if (row.change >= 0 && row.change < r.tolerance && (!r.accept || r.accept(row))) {
      ref.converged = true;
      break;
    }
  }
  if (last) store(ref, std::move(*last));
  if (!ref.converged && r.require_converged)
    throw SolverError("fem_reference: " + r.what + " not converged to " +
                      std::to_string(r.tolerance) +
                      (r.estimated_dofs ? " within max_dofs " + std::to_string(r.max_dofs) : "") +
                      ":\n" + ref.table_text());
}

}  // namespace mssfem::fem_reference::detail
