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
#include "refinement.hpp"

namespace mssfem::fem_reference {

using detail::check_refinement;
using detail::refine;
using detail::Refinement;

namespace {
// Estimate of the DOF count of Q_p on the mesh refined r times (3 per support point): k^3
// support points per brick (k = 2^r p) plus a margin for the boundary layer.
long long estimated_dofs(const mesh::Problem& p, const RefinementStep& s) {
  const double k = std::pow(2.0, s.refinements) * s.degree;
  return static_cast<long long>(3.0 * (1.3 * p.mesh.num_bricks() * k * k * k + p.mesh.num_nodes()));
}

// printf into a string (a table line).
template <class... Args>
std::string line_of(const char* format, Args... args) {
  char line[200];
  std::snprintf(line, sizeof line, format, args...);
  return line;
}

// A convergence table: the header, line(row) for each row, and the verdict with the last
// change (and what `more` adds to it).
template <class Row, class Line>
std::string table_text(const char* header, const std::vector<Row>& table, Line line, bool converged,
                       double final_change, const std::string& more = "") {
  std::ostringstream s;
  s << header;
  for (const auto& r : table) s << line(r);
  s << (converged ? "  converged" : "  NOT CONVERGED") << " (last change " << final_change << more
    << ")\n";
  return s.str();
}

std::string displacement_table_text(const std::vector<ConvergenceRow>& table, bool converged,
                                    double final_change) {
  return table_text(
      "  p  r        DOFs     change    max|u|        iters  seconds  solver\n", table,
      [](const ConvergenceRow& r) {
        return line_of("  %d  %d  %10lld  %9.3e  %12.6e  %5d  %7.2f  %s\n", r.degree, r.refinements,
                       r.dofs, r.change, r.max_abs_u, r.iterations, r.seconds, r.solver.c_str());
      },
      converged, final_change);
}

// The study of options.steps with options' tolerance and DOF budget (what the static,
// finite-strain and modal references share); `what` names it in the error, `label` its steps in
// the progress lines.
template <class Level, class Row>
Refinement<RefinementStep, Level, Row> budgeted_refinement(const mesh::Problem& problem,
                                                           const ConvergenceOptions& options,
                                                           std::string what, std::string label) {
  check_refinement(options.steps.size(), options.tolerance);
  Refinement<RefinementStep, Level, Row> r;
  r.steps = options.steps;
  r.tolerance = options.tolerance;
  r.require_converged = options.require_converged;
  r.estimated_dofs = [&problem](const RefinementStep& s) { return estimated_dofs(problem, s); };
  r.max_dofs = options.max_dofs;
  r.what = std::move(what);
  r.label = std::move(label);
  r.verbose = options.fem.verbose;
  r.on_start = options.on_start;
  return r;
}

// The converged_reference / converged_finite_strain study of `options`: Level is a
// FemSolution or a FiniteStrainSolution (fem_of gives its FemSolution); change is
// max_n |u_k - u_{k-1}| / max_n |u_k| over the sample points.
template <class Level, class FemOf>
Refinement<RefinementStep, Level, ConvergenceRow> displacement_refinement(
    const mesh::Problem& problem, const Eigen::MatrixX3d& sample_points,
    const ConvergenceOptions& options, FemOf fem_of) {
  auto r =
      budgeted_refinement<Level, ConvergenceRow>(problem, options, "reference", "convergence step");
  if (sample_points.rows() == 0)
    throw InputError("fem_reference: convergence needs at least one sample point");
  r.row = [fem_of](const RefinementStep& step, const Level& level) {
    const FemSolution& s = fem_of(level);
    return ConvergenceRow{.degree = step.degree,
                          .refinements = step.refinements,
                          .dofs = s.dofs,
                          .max_abs_u = s.max_abs_u,
                          .iterations = s.iterations,
                          .seconds = s.total_s,
                          .solver = s.solver};
  };
  r.change = [fem_of](const Level& level, const Level& previous) {
    const FemSolution &s = fem_of(level), &prev = fem_of(previous);
    const double scale = s.max_abs_u > 0 ? s.max_abs_u : 1.0;
    return (s.u_at_points - prev.u_at_points).rowwise().norm().maxCoeff() / scale;
  };
  r.on_level = options.on_level;
  return r;
}

// options.fem with the step's degree and refinements.
FemOptions options_of(const ConvergenceOptions& options, const RefinementStep& step) {
  FemOptions o = options.fem;
  o.degree = step.degree;
  o.refinements = step.refinements;
  return o;
}
}  // namespace

std::string ConvergedReference::table_text() const {
  return displacement_table_text(table, converged, final_change);
}
std::string ConvergedFiniteStrain::table_text() const {
  return displacement_table_text(table, converged, final_change);
}

ConvergedReference converged_reference(const mesh::Problem& problem,
                                       const Eigen::MatrixX3d& sample_points,
                                       const ConvergenceOptions& options) {
  auto r = displacement_refinement<FemSolution>(
      problem, sample_points, options,
      [](const FemSolution& s) -> const FemSolution& { return s; });
  r.solve = [&](const RefinementStep& step) {
    return solve_fem(problem, options_of(options, step), sample_points);
  };
  ConvergedReference ref;
  refine(r, ref, [](ConvergedReference& c, FemSolution&& s) { c.solution = std::move(s); });
  return ref;
}

ConvergedFiniteStrain converged_finite_strain(const mesh::Problem& problem,
                                              const Eigen::MatrixX3d& sample_points,
                                              const ConvergenceOptions& options,
                                              const FiniteStrainOptions& finite_strain) {
  auto r = displacement_refinement<FiniteStrainSolution>(
      problem, sample_points, options,
      [](const FiniteStrainSolution& s) -> const FemSolution& { return s.fem; });
  FiniteStrainOptions fs = finite_strain;
  fs.keep_field = true;
  r.solve = [&](const RefinementStep& step) {
    FiniteStrainSolution s =
        solve_fem_finite_strain(problem, options_of(options, step), fs, sample_points);
    fs.initial_guess = std::move(s.field);  // nested iteration: the next level starts here
    return s;
  };
  const auto displacement_row = r.row;
  r.row = [displacement_row](const RefinementStep& step, const FiniteStrainSolution& s) {
    ConvergenceRow row = displacement_row(step, s);
    row.newton_iterations = s.newton_iterations;
    row.nested = s.from_initial_guess;
    return row;
  };
  ConvergedFiniteStrain ref;
  refine(r, ref,
         [](ConvergedFiniteStrain& c, FiniteStrainSolution&& s) { c.solution = std::move(s); });
  return ref;
}

std::string ConvergedModes::table_text() const {
  return fem_reference::table_text(
      "  p  r        DOFs     change  seconds  f_1 .. f_n (Hz)\n", table,
      [](const ModalConvergenceRow& r) {
        std::ostringstream s;
        s << line_of("  %d  %d  %10lld  %9.3e  %7.2f ", r.degree, r.refinements, r.dofs, r.change,
                     r.seconds);
        for (Eigen::Index k = 0; k < r.frequency_hz.size(); ++k) s << " " << r.frequency_hz[k];
        s << "\n";
        return s.str();
      },
      converged, final_change);
}

ConvergedModes converged_modes(const mesh::Problem& problem, int modes,
                               const Eigen::MatrixX3d& sample_points,
                               const ConvergenceOptions& options) {
  auto r = budgeted_refinement<FemModes, ModalConvergenceRow>(problem, options, "modal reference",
                                                              "modal step");
  r.solve = [&](const RefinementStep& step) {
    return solve_fem_modes(problem, options_of(options, step), modes, sample_points);
  };
  r.row = [](const RefinementStep& step, const FemModes& m) {
    return ModalConvergenceRow{.degree = step.degree,
                               .refinements = step.refinements,
                               .dofs = m.dofs,
                               .frequency_hz = m.frequency_hz,
                               .seconds = m.seconds};
  };
  // max_k |f_k - f_k(previous)| / f_k
  r.change = [](const FemModes& m, const FemModes& previous) {
    return ((m.frequency_hz - previous.frequency_hz).array().abs() / m.frequency_hz.array())
        .maxCoeff();
  };
  ConvergedModes ref;
  refine(r, ref, [](ConvergedModes& c, FemModes&& m) { c.modes = std::move(m); });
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
    throw InputError(
        "fem_reference: mode acceleration needs the modes' static response and "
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
  std::ostringstream truncation;
  truncation << ", truncation " << final_truncation;
  return fem_reference::table_text(
      "  p  r  modes  highest Hz        DOFs     change  truncation  seconds\n", table,
      [](const TransientConvergenceRow& r) {
        return line_of("  %d  %d  %5d  %10.2f  %10lld  %9.3e  %10.3e  %7.2f\n", r.step.degree,
                       r.step.refinements, r.step.modes, r.highest_hz, r.dofs, r.change,
                       r.truncation, r.seconds);
      },
      converged, final_change, truncation.str());
}

namespace {
// The transient reference's checks beyond check_refinement (InputError).
void check_transient_input(const mesh::Problem& problem, const Eigen::VectorXd& times) {
  if (times.size() == 0 || !times.allFinite() || times(0) < 0)
    throw InputError("fem_reference: transient times must be finite, >= 0 and at least one");
  for (Eigen::Index k = 1; k < times.size(); ++k)
    if (!(times(k) > times(k - 1)))
      throw InputError("fem_reference: transient times must be ascending (time " +
                       std::to_string(k) + ")");
  // What the mode-acceleration response assumes: body loads only, held sets at zero.
  if (!problem.tractions.empty() || !problem.point_loads.empty())
    throw InputError(
        "fem_reference: the transient reference takes body loads only (gravity, "
        "body force): the problem has surface tractions or point loads");
  for (const auto& d : problem.dirichlet)
    if (d.field || !d.value.isZero())
      throw InputError("fem_reference: the transient reference holds the Dirichlet set '" + d.set +
                       "' at zero; it has a non-zero prescribed value");
}

// One step of the transient study: its modes and their mode-acceleration history.
struct TransientLevel {
  FemModes modes;
  Eigen::MatrixXd u;  // #times by 3P
  double scale = 1;   // max |u|, or 1 when u = 0
};
}  // namespace

ConvergedTransient converged_transient(const mesh::Problem& problem, const Eigen::MatrixX3d& points,
                                       const Eigen::VectorXd& times,
                                       const std::vector<TransientStep>& steps, double tolerance,
                                       bool require_converged) {
  check_refinement(steps.size(), tolerance);
  check_transient_input(problem, times);
  Refinement<TransientStep, TransientLevel, TransientConvergenceRow> r;
  r.steps = steps;
  r.tolerance = tolerance;
  r.require_converged = require_converged;
  r.what = "transient reference";
  r.solve = [&](const TransientStep& st) {
    if (st.modes < 2)
      throw InputError(
          "fem_reference: a transient step needs >= 2 modes (its truncation "
          "estimate compares n with n/2); got " +
          std::to_string(st.modes));
    FemOptions o;
    o.degree = st.degree;
    o.refinements = st.refinements;
    TransientLevel level;
    level.modes = solve_fem_modes(problem, o, st.modes, points);
    level.u = mode_acceleration_history(level.modes, times);
    const double max_u = level.u.cwiseAbs().maxCoeff();
    level.scale = max_u > 0 ? max_u : 1.0;
    return level;
  };
  r.row = [&](const TransientStep& st, const TransientLevel& level) {
    const FemModes& m = level.modes;
    const Eigen::MatrixXd u_half = mode_acceleration_history(m, times, st.modes / 2);
    return TransientConvergenceRow{
        .step = st,
        .dofs = m.dofs,
        .truncation = (level.u - u_half).cwiseAbs().maxCoeff() / level.scale,
        .highest_hz = m.frequency_hz(m.frequency_hz.size() - 1),
        .seconds = m.seconds};
  };
  // max |u_k - u_{k-1}| / max |u_k| over the histories
  r.change = [](const TransientLevel& level, const TransientLevel& previous) {
    return (level.u - previous.u).cwiseAbs().maxCoeff() / level.scale;
  };
  r.accept = [tolerance](const TransientConvergenceRow& row) { return row.truncation < tolerance; };
  ConvergedTransient ref;
  refine(r, ref, [&times](ConvergedTransient& c, TransientLevel&& level) {
    const TransientConvergenceRow& row = c.table.back();
    c.final_truncation = row.truncation;
    c.history.time = times;
    c.history.u_at_points = std::move(level.u);
    c.history.dofs = level.modes.dofs;
    c.history.degree = row.step.degree;
    c.history.refinements = row.step.refinements;
    c.history.seconds = level.modes.seconds;
    c.modes = std::move(level.modes);
  });
  return ref;
}

}  // namespace mssfem::fem_reference
