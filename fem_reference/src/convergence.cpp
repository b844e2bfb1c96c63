// Converged reference: refine (degree, refinements) until the sampled field stops changing.
// No deal.II here.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::fem_reference {

namespace {
// Estimate of the DOF count of Q_p on the mesh refined r times (3 per support point): k^3
// support points per brick (k = 2^r p) plus a margin for the boundary layer.
long long estimated_dofs(const mesh::Problem& p, const RefinementStep& s) {
  const double k = std::pow(2.0, s.refinements) * s.degree;
  return static_cast<long long>(3.0 * (1.3 * p.mesh.num_bricks() * k * k * k + p.mesh.num_nodes()));
}
}  // namespace

std::string ConvergedReference::table_text() const {
  std::ostringstream s;
  s << "  p  r        DOFs     change    max|u|        iters  seconds  solver\n";
  for (const auto& r : table) {
    char line[200];
    std::snprintf(line, sizeof line, "  %d  %d  %10lld  %9.3e  %12.6e  %5d  %7.2f  %s\n", r.degree,
                  r.refinements, r.dofs, r.change, r.max_abs_u, r.iterations, r.seconds,
                  r.solver.c_str());
    s << line;
  }
  s << (converged ? "  converged" : "  NOT CONVERGED") << " (last change " << final_change << ")\n";
  return s.str();
}

ConvergedReference converged_reference(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& sample_points,
                                       const ConvergenceOptions& options) {
  if (options.steps.empty()) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(options.tolerance > 0))
    throw InputError("fem_reference: convergence tolerance must be > 0");
  if (sample_points.rows() == 0)
    throw InputError("fem_reference: convergence needs at least one sample point");
  ConvergedReference ref;
  Eigen::MatrixX3d previous;
  for (const auto& step : options.steps) {
    if (!ref.table.empty() && estimated_dofs(problem, step) > options.max_dofs) continue;
    FemOptions o = options.fem;
    o.degree = step.degree;
    o.refinements = step.refinements;
    FemSolution s = solve_fem(problem, o, sample_points);
    ConvergenceRow row;
    row.degree = step.degree;
    row.refinements = step.refinements;
    row.dofs = s.dofs;
    row.max_abs_u = s.max_abs_u;
    row.iterations = s.iterations;
    row.seconds = s.total_s;
    row.solver = s.solver;
    if (previous.rows() > 0) {
      const double scale = s.max_abs_u > 0 ? s.max_abs_u : 1.0;
      row.change = (s.u_at_points - previous).rowwise().norm().maxCoeff() / scale;
      ref.final_change = row.change;
    }
    previous = s.u_at_points;
    ref.solution = std::move(s);
    ref.table.push_back(row);
    if (options.fem.verbose && mpi_rank() == 0)
      std::cerr << "fem_reference: convergence step Q" << row.degree << " r" << row.refinements
                << ": " << row.dofs << " DOFs, change " << row.change << "\n";
    if (row.change >= 0 && row.change < options.tolerance) {
      ref.converged = true;
      break;
    }
  }
  if (!ref.converged && options.require_converged)
    throw SolverError("fem_reference: reference not converged to " +
                      std::to_string(options.tolerance) + " within max_dofs " +
                      std::to_string(options.max_dofs) + ":\n" + ref.table_text());
  return ref;
}

std::string ConvergedModes::table_text() const {
  std::ostringstream s;
  s << "  p  r        DOFs     change  seconds  f_1 .. f_n (Hz)\n";
  for (const auto& r : table) {
    char line[200];
    std::snprintf(line, sizeof line, "  %d  %d  %10lld  %9.3e  %7.2f ", r.degree, r.refinements,
                  r.dofs, r.change, r.seconds);
    s << line;
    for (Eigen::Index k = 0; k < r.frequency_hz.size(); ++k) s << " " << r.frequency_hz[k];
    s << "\n";
  }
  s << (converged ? "  converged" : "  NOT CONVERGED") << " (last change " << final_change << ")\n";
  return s.str();
}

ConvergedModes converged_modes(const mesh::Problem& problem, int modes,
                               const Eigen::MatrixX3d& sample_points,
                               const ConvergenceOptions& options) {
  if (options.steps.empty()) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(options.tolerance > 0))
    throw InputError("fem_reference: convergence tolerance must be > 0");
  ConvergedModes ref;
  for (const auto& step : options.steps) {
    if (!ref.table.empty() && estimated_dofs(problem, step) > options.max_dofs) continue;
    FemOptions o = options.fem;
    o.degree = step.degree;
    o.refinements = step.refinements;
    FemModes m = solve_fem_modes(problem, o, modes, sample_points);
    ModalConvergenceRow row;
    row.degree = step.degree;
    row.refinements = step.refinements;
    row.dofs = m.dofs;
    row.frequency_hz = m.frequency_hz;
    row.seconds = m.seconds;
    if (!ref.table.empty()) {
      const Eigen::VectorXd& prev = ref.table.back().frequency_hz;
      row.change = ((m.frequency_hz - prev).array().abs() / m.frequency_hz.array()).maxCoeff();
      ref.final_change = row.change;
    }
    ref.modes = std::move(m);
    ref.table.push_back(row);
    if (options.fem.verbose)
      std::cerr << "fem_reference: modal step Q" << row.degree << " r" << row.refinements << ": "
                << row.dofs << " DOFs, change " << row.change << "\n";
    if (row.change >= 0 && row.change < options.tolerance) {
      ref.converged = true;
      break;
    }
  }
  if (!ref.converged && options.require_converged)
    throw SolverError("fem_reference: modal reference not converged to " +
                      std::to_string(options.tolerance) + " within max_dofs " +
                      std::to_string(options.max_dofs) + ":\n" + ref.table_text());
  return ref;
}

std::string ConvergedTransient::table_text() const {
  std::ostringstream s;
  s << "  p  r  steps/period        DOFs     change  seconds\n";
  for (const auto& r : table) {
    char line[160];
    std::snprintf(line, sizeof line, "  %d  %d  %12d  %10lld  %9.3e  %7.2f\n", r.step.degree,
                  r.step.refinements, r.step.steps_per_period, r.dofs, r.change, r.seconds);
    s << line;
  }
  s << (converged ? "  converged" : "  NOT CONVERGED") << " (last change " << final_change << ")\n";
  return s.str();
}

ConvergedTransient converged_transient(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& points, double period,
                                       double duration, const std::vector<TransientStep>& steps,
                                       double tolerance, bool require_converged) {
  if (steps.empty()) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(tolerance > 0)) throw InputError("fem_reference: convergence tolerance must be > 0");
  if (!(period > 0) || !(duration > 0))
    throw InputError("fem_reference: transient period and duration must be > 0");
  ConvergedTransient ref;
  for (const auto& st : steps) {
    FemOptions o;
    o.degree = st.degree;
    o.refinements = st.refinements;
    TransientOptions to;
    to.dt = period / st.steps_per_period;
    to.steps = static_cast<int>(std::ceil(duration / to.dt - 1e-9));
    to.energy = false;
    FemTransient h = solve_fem_transient(problem, o, to, points);
    TransientConvergenceRow row;
    row.step = st;
    row.dofs = h.dofs;
    row.seconds = h.seconds;
    if (!ref.table.empty()) {
      // The previous history at the new times (linear interpolation; exact where they coincide).
      const FemTransient& prev = ref.history;
      double diff = 0;
      for (Eigen::Index k = 0; k < h.time.size(); ++k) {
        const double t = h.time(k);
        Eigen::Index j = std::min<Eigen::Index>(
            static_cast<Eigen::Index>(t / (prev.time(1) - prev.time(0))), prev.time.size() - 2);
        j = std::max<Eigen::Index>(j, 0);
        const double w = std::clamp((t - prev.time(j)) / (prev.time(j + 1) - prev.time(j)), 0.0, 1.0);
        const Eigen::RowVectorXd p = (1 - w) * prev.u_at_points.row(j) + w * prev.u_at_points.row(j + 1);
        diff = std::max(diff, (h.u_at_points.row(k) - p).cwiseAbs().maxCoeff());
      }
      const double scale = h.u_at_points.cwiseAbs().maxCoeff();
      row.change = diff / (scale > 0 ? scale : 1.0);
      ref.final_change = row.change;
    }
    ref.history = std::move(h);
    ref.table.push_back(row);
    if (row.change >= 0 && row.change < tolerance) {
      ref.converged = true;
      break;
    }
  }
  if (!ref.converged && require_converged)
    throw SolverError("fem_reference: transient reference not converged to " +
                      std::to_string(tolerance) + ":\n" + ref.table_text());
  return ref;
}

}  // namespace mssfem::fem_reference
