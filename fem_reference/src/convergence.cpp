// Converged reference: refine (degree, refinements) until the sampled field stops changing.
// No deal.II here.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <utility>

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

std::string table_text(const std::vector<ConvergenceRow>& table, bool converged,
                       double final_change) {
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

// Refines along options.steps until the sampled displacements change by < tolerance: solve(o)
// returns a result, fem_of(result) its FemSolution; ref gets the table and the last result.
template <class Result, class Solve, class Fem, class Annotate>
void converge(const mesh::Problem& problem, const Eigen::MatrixX3d& sample_points,
              const ConvergenceOptions& options, Solve solve, Fem fem_of, Annotate annotate,
              Result& ref) {
  if (options.steps.empty()) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(options.tolerance > 0))
    throw InputError("fem_reference: convergence tolerance must be > 0");
  if (sample_points.rows() == 0)
    throw InputError("fem_reference: convergence needs at least one sample point");
  Eigen::MatrixX3d previous;
  for (const auto& step : options.steps) {
    if (!ref.table.empty() && estimated_dofs(problem, step) > options.max_dofs) continue;
    if (options.on_start) options.on_start(step, estimated_dofs(problem, step));
    FemOptions o = options.fem;
    o.degree = step.degree;
    o.refinements = step.refinements;
    auto result = solve(o);
    const FemSolution& s = fem_of(result);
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
    annotate(result, row);
    ref.solution = std::move(result);
    ref.table.push_back(row);
    if (options.on_level) options.on_level(row);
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
}
}  // namespace

std::string ConvergedReference::table_text() const {
  return fem_reference::table_text(table, converged, final_change);
}
std::string ConvergedFiniteStrain::table_text() const {
  return fem_reference::table_text(table, converged, final_change);
}

ConvergedReference converged_reference(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& sample_points,
                                       const ConvergenceOptions& options) {
  ConvergedReference ref;
  converge(
      problem, sample_points, options,
      [&](const FemOptions& o) { return solve_fem(problem, o, sample_points); },
      [](const FemSolution& s) -> const FemSolution& { return s; },
      [](const FemSolution&, ConvergenceRow&) {}, ref);
  return ref;
}

ConvergedFiniteStrain converged_finite_strain(const mesh::Problem& problem,
                                              const Eigen::MatrixX3d& sample_points,
                                              const ConvergenceOptions& options,
                                              const FiniteStrainOptions& finite_strain) {
  ConvergedFiniteStrain ref;
  FiniteStrainOptions fs = finite_strain;
  fs.keep_field = true;
  converge(
      problem, sample_points, options,
      [&](const FemOptions& o) {
        FiniteStrainSolution s = solve_fem_finite_strain(problem, o, fs, sample_points);
        fs.initial_guess = std::move(s.field);  // nested iteration: the next level starts here
        return s;
      },
      [](const FiniteStrainSolution& s) -> const FemSolution& { return s.fem; },
      [](const FiniteStrainSolution& s, ConvergenceRow& row) {
        row.newton_iterations = s.newton_iterations;
        row.nested = s.from_initial_guess;
      },
      ref);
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
    if (options.on_start) options.on_start(step, estimated_dofs(problem, step));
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

Eigen::MatrixXd mode_acceleration_history(const FemModes& m, const Eigen::VectorXd& times, int n) {
  const auto total = static_cast<int>(m.omega2.size());
  if (n < 0) n = total;
  if (n > total)
    throw InputError("fem_reference: mode acceleration on " + std::to_string(n) +
                     " modes, but only " + std::to_string(total) + " were computed");
  const Eigen::Index P = m.static_at_points.rows();
  if (P == 0 || m.participation.size() != total)
    throw InputError("fem_reference: mode acceleration needs the modes' static response and "
                     "participations (solve_fem_modes)");
  Eigen::RowVectorXd u_static(3 * P);
  for (Eigen::Index i = 0; i < P; ++i) u_static.segment<3>(3 * i) = m.static_at_points.row(i);
  Eigen::MatrixXd u = u_static.replicate(times.size(), 1);
  for (int k = 0; k < n; ++k) {
    if (!(m.omega2(k) > 0))
      throw SolverError("fem_reference: mode acceleration needs omega^2 > 0; mode " +
                        std::to_string(k) + " has " + std::to_string(m.omega2(k)));
    const double omega = std::sqrt(m.omega2(k)), q = m.participation(k) / m.omega2(k);
    const Eigen::MatrixX3d& s = m.shapes_at_points[static_cast<size_t>(k)];
    Eigen::RowVectorXd shape(3 * P);
    for (Eigen::Index i = 0; i < P; ++i) shape.segment<3>(3 * i) = s.row(i);
    for (Eigen::Index t = 0; t < times.size(); ++t)
      u.row(t) -= (q * std::cos(omega * times(t))) * shape;
  }
  return u;
}

std::string ConvergedTransient::table_text() const {
  std::ostringstream s;
  s << "  p  r  modes  highest Hz        DOFs     change  truncation  seconds\n";
  for (const auto& r : table) {
    char line[200];
    std::snprintf(line, sizeof line, "  %d  %d  %5d  %10.2f  %10lld  %9.3e  %10.3e  %7.2f\n",
                  r.step.degree, r.step.refinements, r.step.modes, r.highest_hz, r.dofs, r.change,
                  r.truncation, r.seconds);
    s << line;
  }
  s << (converged ? "  converged" : "  NOT CONVERGED") << " (last change " << final_change
    << ", truncation " << final_truncation << ")\n";
  return s.str();
}

ConvergedTransient converged_transient(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& points, const Eigen::VectorXd& times,
                                       const std::vector<TransientStep>& steps, double tolerance,
                                       bool require_converged) {
  if (steps.empty()) throw InputError("fem_reference: convergence needs >= 1 step");
  if (!(tolerance > 0)) throw InputError("fem_reference: convergence tolerance must be > 0");
  if (times.size() == 0 || !times.allFinite() || times(0) < 0)
    throw InputError("fem_reference: transient times must be finite, >= 0 and at least one");
  for (Eigen::Index k = 1; k < times.size(); ++k)
    if (!(times(k) > times(k - 1)))
      throw InputError("fem_reference: transient times must be ascending (time " +
                       std::to_string(k) + ")");
  // What the mode-acceleration response assumes: body loads only, held sets at zero.
  if (!problem.tractions.empty() || !problem.point_loads.empty())
    throw InputError("fem_reference: the transient reference takes body loads only (gravity, "
                     "body force): the problem has surface tractions or point loads");
  for (const auto& d : problem.dirichlet)
    if (d.field || !d.value.isZero())
      throw InputError("fem_reference: the transient reference holds the Dirichlet set '" +
                       d.set + "' at zero; it has a non-zero prescribed value");
  ConvergedTransient ref;
  for (const auto& st : steps) {
    if (st.modes < 2)
      throw InputError("fem_reference: a transient step needs >= 2 modes (its truncation "
                       "estimate compares n with n/2); got " + std::to_string(st.modes));
    FemOptions o;
    o.degree = st.degree;
    o.refinements = st.refinements;
    FemModes m = solve_fem_modes(problem, o, st.modes, points);
    const Eigen::MatrixXd u = mode_acceleration_history(m, times);
    const Eigen::MatrixXd u_half = mode_acceleration_history(m, times, st.modes / 2);
    const double max_u = u.cwiseAbs().maxCoeff(), scale = max_u > 0 ? max_u : 1.0;
    TransientConvergenceRow row;
    row.step = st;
    row.dofs = m.dofs;
    row.seconds = m.seconds;
    row.highest_hz = m.frequency_hz(m.frequency_hz.size() - 1);
    row.truncation = (u - u_half).cwiseAbs().maxCoeff() / scale;
    if (!ref.table.empty())
      row.change = (u - ref.history.u_at_points).cwiseAbs().maxCoeff() / scale;
    ref.final_change = row.change;
    ref.final_truncation = row.truncation;
    ref.history.time = times;
    ref.history.u_at_points = u;
    ref.history.dofs = m.dofs;
    ref.history.degree = st.degree;
    ref.history.refinements = st.refinements;
    ref.history.seconds = m.seconds;
    ref.modes = std::move(m);
    ref.table.push_back(row);
    if (row.change >= 0 && row.change < tolerance && row.truncation < tolerance) {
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
