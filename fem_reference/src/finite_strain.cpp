// Finite-strain (total Lagrangian) hyperelastic reference (docs/finite_strain.md): the residual
// R(u) = int P(F) : Grad N_i dV - s f_ext and its tangent int Grad N_i : A : Grad N_j dV on Q_p,
// Newton with a backtracking line search on load increments halved on failure. The loads are
// the static path's (dead_loads.hpp), the linear solves its solvers (shared_solve.hpp).
#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_sparsity_pattern.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/data_postprocessor.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <map>
#include <sstream>

#include "assembly_kernels.hpp"
#include "dead_loads.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/materials/hyperelastic.hpp"
#include "mssfem/mesh/error.hpp"
#include "nested_iteration.hpp"
#include "problem_setup.hpp"
#include "shared_solve.hpp"

namespace mssfem::fem_reference {
namespace {

using namespace dealii;
using detail::where;
constexpr int dim = 3;
using Clock = std::chrono::steady_clock;
using Vec = TrilinosWrappers::MPI::Vector;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// det F at the output's patch points (.vtu field "det_F").
class DetFPostprocessor : public DataPostprocessorScalar<dim> {
 public:
  DetFPostprocessor() : DataPostprocessorScalar<dim>("det_F", update_gradients) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<dim>& in,
                             std::vector<Vector<double>>& out) const override {
    for (size_t q = 0; q < in.solution_gradients.size(); ++q) {
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      for (unsigned i = 0; i < dim; ++i)
        for (unsigned J = 0; J < dim; ++J) F(i, J) += in.solution_gradients[q][i][J];
      out[q](0) = F.determinant();
    }
  }
};

/// What one assembly pass measured (global over the ranks).
struct PassInfo {
  double free_norm = 0;      ///< |s f_ext - f_int| over the unconstrained DOFs
  double internal_norm = 0;  ///< |f_int| over all DOFs (reactions included): the force scale
  double potential = 0;      ///< int W dV - s f_ext . u, J: the merit function of the search
  double min_J = std::numeric_limits<double>::infinity();
  long long min_J_brick = -1;               ///< coarse cell (= brick) of the smallest det F
  std::array<double, 3> min_J_at{0, 0, 0};  ///< its quadrature point, rest position, m
  bool finite = true;
};

class FiniteStrainProblem {
 public:
  FiniteStrainProblem(const mesh::Problem& p, const FemOptions& o, const FiniteStrainOptions& fs);
  FiniteStrainSolution run(const Eigen::MatrixX3d& pts, const std::string& vtu_path);

 private:
  void setup_system();
  void assemble_loads();
  /// rhs = s f_ext - f_int(u) condensed by `c`, and the tangent into `matrix` when with_matrix.
  PassInfo assemble(const Vec& u_owned, double s, const AffineConstraints<double>& c,
                    bool with_matrix);
  /// Dirichlet rows with the inhomogeneity s g - u (what is left to apply), plus hanging nodes.
  AffineConstraints<double> gap_constraints(const Vec& u_ghost, double s, double& max_gap) const;
  /// Newton at load factor s from u_owned (updated); false if it fails (failure info in `last`).
  bool newton(double s, LoadStepReport& rep, PassInfo& last, std::vector<double>& residuals,
              int max_iterations);
  std::string failure_message(double s, double increment, const PassInfo& last,
                              double last_rel) const;

  const Clock::time_point t_start;
  const mesh::Problem& p;
  const FemOptions& o;
  const FiniteStrainOptions& fs;
  const MPI_Comm comm;
  const bool talk;
  const materials::Lame lame;
  double size_scale = 1;  // bounding-box diagonal, m
  // Q_p^3 on the (refined, transformed) brick mesh, DoFs support-point-wise; its `prescribed`
  // are the Dirichlet values g at the full load.
  const detail::ProblemSetup setup;
  const DoFHandler<dim>& dof_handler;
  const FESystem<dim>& fe;
  const Mapping<dim>& mapping;
  const IndexSet &owned, &relevant;
  const AffineConstraints<double> homogeneous;  // hanging nodes + zero Dirichlet rows
  TrilinosWrappers::SparsityPattern sparsity;
  TrilinosWrappers::SparseMatrix matrix;
  Vec f_ext, rhs, f_int, u_owned;
  FemSolution sol;
};

FiniteStrainProblem::FiniteStrainProblem(const mesh::Problem& p_, const FemOptions& o_,
                                         const FiniteStrainOptions& fs_)
    : t_start(Clock::now()),
      p(p_),
      o(o_),
      fs(fs_),
      comm(o.distributed ? MPI_COMM_WORLD : MPI_COMM_SELF),
      talk(o.verbose && Utilities::MPI::this_mpi_process(MPI_COMM_WORLD) == 0),
      lame(materials::lame(p.material)),
      setup(p, o, comm, /*support_point_wise=*/true),
      dof_handler(setup.dof_handler),
      fe(setup.fe),
      mapping(setup.mapping),
      owned(setup.owned),
      relevant(setup.relevant),
      homogeneous(setup.constraints()) {
  sol.degree = o.degree;
  sol.refinements = o.refinements;
  sol.mpi_ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(comm));
  sol.cells = setup.cells();
  sol.dofs = setup.dofs();
  const Eigen::Vector3d lo = p.mesh.nodes.colwise().minCoeff(),
                        hi = p.mesh.nodes.colwise().maxCoeff();
  size_scale = (hi - lo).norm();
}

// The tangent's sparsity and the vectors.
void FiniteStrainProblem::setup_system() {
  sparsity.reinit(owned, owned, relevant, comm);
  DoFTools::make_sparsity_pattern(dof_handler, sparsity, homogeneous, false,
                                  Utilities::MPI::this_mpi_process(comm));
  sparsity.compress();
  matrix.reinit(sparsity);
  for (Vec* v : {&f_ext, &rhs, &f_int, &u_owned}) v->reinit(owned, comm);
  if (talk)
    std::cerr << where() << "finite strain (" << materials::law_name(fs.law) << ") Q" << o.degree
              << " r=" << o.refinements << ": " << sol.cells << " cells, " << sol.dofs << " DOFs\n";
}

// The dead load vector f_ext (full load), condensed by the homogeneous constraints.
void FiniteStrainProblem::assemble_loads() {
  const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
  const QGauss<dim - 1> face_quad(static_cast<unsigned>(o.degree + 1));
  FEValues<dim> fev(mapping, fe, quad,
                    update_values | update_JxW_values | update_quadrature_points);
  FEFaceValues<dim> fefv(mapping, fe, face_quad,
                         update_values | update_JxW_values | update_quadrature_points);
  const detail::DeadLoads loads(p, o, setup.ids);
  Vector<double> cell_rhs(fe.n_dofs_per_cell());
  std::vector<types::global_dof_index> dofs(fe.n_dofs_per_cell());
  for (const auto& cell : dof_handler.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fev.reinit(cell);
    cell_rhs = 0;
    loads.add_cell_loads(cell, fev, fefv, cell_rhs);
    cell->get_dof_indices(dofs);
    homogeneous.distribute_local_to_global(cell_rhs, dofs, f_ext);
  }
  loads.add_point_loads(dof_handler, homogeneous, f_ext);
  f_ext.compress(VectorOperation::add);
}

// Cell by cell: F = I + sum_i u_i e_{c_i} (x) Grad N_i at each quadrature point; the internal
// force int P : Grad N_i dV (eq. (7)) and the tangent int Grad N_i . A . Grad N_j dV (eq. (8)),
// contracted in two stages, t_i = Grad N_i . A (9 numbers per shape), then t_i . Grad N_j.
PassInfo FiniteStrainProblem::assemble(const Vec& u_in, const double s,
                                       const AffineConstraints<double>& c, const bool with_matrix) {
  Vec u(owned, relevant, comm);
  u = u_in;
  rhs = 0;
  f_int = 0;
  if (with_matrix) matrix = 0;
  const QGauss<dim> quad(static_cast<unsigned>(o.degree + 1));
  FEValues<dim> fev(mapping, fe, quad,
                    update_gradients | update_JxW_values | update_quadrature_points);
  const unsigned ndpc = fe.n_dofs_per_cell(), nq = quad.size();
  FullMatrix<double> cell_matrix(ndpc, ndpc);
  Vector<double> cell_rhs(ndpc), cell_f(ndpc), cell_u(ndpc);
  std::vector<types::global_dof_index> dofs(ndpc);
  std::vector<unsigned> comp(ndpc);
  for (unsigned i = 0; i < ndpc; ++i) comp[i] = fe.system_to_component_index(i).first;
  std::vector<Tensor<1, dim>> grad(ndpc);
  std::vector<std::array<double, 9>> t(ndpc);
  PassInfo info;
  double strain_energy = 0;
  for (const auto& cell : dof_handler.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fev.reinit(cell);
    cell->get_dof_values(u, cell_u);
    cell_f = 0;
    if (with_matrix) cell_matrix = 0;
    for (unsigned q = 0; q < nq; ++q) {
      Eigen::Matrix3d F = Eigen::Matrix3d::Identity();
      for (unsigned i = 0; i < ndpc; ++i) {
        grad[i] = fev.shape_grad(i, q);
        for (unsigned J = 0; J < dim; ++J) F(comp[i], J) += cell_u(i) * grad[i][J];
      }
      const double detF = F.determinant();
      if (!std::isfinite(detF)) {
        info.finite = false;
      } else if (detF < info.min_J) {
        info.min_J = detF;
        info.min_J_brick = static_cast<long long>(cell->id().get_coarse_cell_id());
        const auto& x = fev.quadrature_point(q);
        info.min_J_at = {x[0], x[1], x[2]};
      }
      if (!(detF > 0)) continue;  // inverted: the pass is rejected (min_J <= 0)
      const double jxw = fev.JxW(q);
      const Eigen::Matrix3d P = materials::first_piola(fs.law, lame, F);
      strain_energy += materials::strain_energy_density(fs.law, lame, F) * jxw;
      for (unsigned i = 0; i < ndpc; ++i) {
        double v = 0;
        for (unsigned J = 0; J < dim; ++J) v += P(comp[i], J) * grad[i][J];
        cell_f(i) += v * jxw;
      }
      if (!with_matrix) continue;
      const materials::Tangent A = materials::first_piola_tangent(fs.law, lame, F);
      for (unsigned i = 0; i < ndpc; ++i) {
        const unsigned row = 3 * comp[i];
        for (unsigned kl = 0; kl < 9; ++kl)
          t[i][kl] = (grad[i][0] * A(row, kl) + grad[i][1] * A(row + 1, kl) +
                      grad[i][2] * A(row + 2, kl)) *
                     jxw;
      }
      for (unsigned i = 0; i < ndpc; ++i)
        for (unsigned j = i; j < ndpc; ++j) {
          const double* ti = &t[i][3 * comp[j]];
          cell_matrix(i, j) += ti[0] * grad[j][0] + ti[1] * grad[j][1] + ti[2] * grad[j][2];
        }
    }
    if (!cell_f.all_zero() && !std::isfinite(cell_f.l2_norm())) info.finite = false;
    if (with_matrix)
      for (unsigned i = 0; i < ndpc; ++i)
        for (unsigned j = 0; j < i; ++j) cell_matrix(i, j) = cell_matrix(j, i);
    cell->get_dof_indices(dofs);
    f_int.add(dofs, cell_f);
    cell_rhs = cell_f;
    cell_rhs *= -1;
    if (with_matrix)
      c.distribute_local_to_global(cell_matrix, cell_rhs, dofs, matrix, rhs);
    else
      c.distribute_local_to_global(cell_rhs, dofs, rhs);
  }
  if (with_matrix) matrix.compress(VectorOperation::add);
  rhs.compress(VectorOperation::add);
  f_int.compress(VectorOperation::add);
  rhs.add(s, f_ext);
  // Global: norms, the smallest det F and where it is (broadcast from its rank).
  info.internal_norm = f_int.l2_norm();
  info.potential = Utilities::MPI::sum(strain_energy, comm) - s * (f_ext * u_in);
  info.finite = Utilities::MPI::min(info.finite ? 1.0 : 0.0, comm) > 0;
  const auto mm = Utilities::MPI::min_max_avg(info.min_J, comm);
  info.min_J = mm.min;
  std::array<double, 4> where_at{static_cast<double>(info.min_J_brick), info.min_J_at[0],
                                 info.min_J_at[1], info.min_J_at[2]};
  where_at = Utilities::MPI::broadcast(comm, where_at, mm.min_index);
  info.min_J_brick = static_cast<long long>(where_at[0]);
  info.min_J_at = {where_at[1], where_at[2], where_at[3]};
  if (!with_matrix) info.free_norm = rhs.l2_norm();  // homogeneous c: constrained rows are 0
  if (!std::isfinite(info.free_norm) || !std::isfinite(info.internal_norm)) info.finite = false;
  return info;
}

AffineConstraints<double> FiniteStrainProblem::gap_constraints(const Vec& u_ghost, const double s,
                                                               double& max_gap) const {
  double gap = 0;
  AffineConstraints<double> c =
      setup.constraints([&](const types::global_dof_index dof, const double g) {
        const double d = s * g - u_ghost[dof];
        if (owned.is_element(dof)) gap = std::max(gap, std::abs(d));
        return d;
      });
  max_gap = Utilities::MPI::max(gap, comm);
  return c;
}

bool FiniteStrainProblem::newton(const double s, LoadStepReport& rep, PassInfo& last,
                                 std::vector<double>& residuals, const int max_iterations) {
  residuals.clear();
  PassInfo cur = assemble(u_owned, s, homogeneous, false);
  last = cur;
  const double f_ext_norm = s * f_ext.l2_norm();
  for (int it = 0; it <= max_iterations; ++it) {
    Vec u_ghost(owned, relevant, comm);
    u_ghost = u_owned;
    double max_gap = 0;
    const AffineConstraints<double> c = gap_constraints(u_ghost, s, max_gap);
    const double scale = std::max({f_ext_norm, cur.internal_norm, 1e-300});
    const double rel = cur.free_norm / scale;
    residuals.push_back(rel);
    rep.relative_residual = rel;
    rep.min_J = cur.min_J;
    if (max_gap == 0 && rel <= fs.newton_rtol) return true;
    if (it == max_iterations) break;
    const auto t_asm = Clock::now();
    assemble(u_owned, s, c, true);
    sol.assemble_s += seconds_since(t_asm);
    const auto t_solve = Clock::now();
    Vec du(owned, comm);
    if (rhs.l2_norm() > 0) {
      // Inexact Newton (an iterative solver): CG to 1e-2 of the relative residual, within
      // [cg_rtol, 1e-4]; the quadratic phase is kept, the early steps cost fewer CG iterations.
      FemOptions ok = o;
      ok.cg_rtol = std::clamp(1e-2 * rel, o.cg_rtol, std::max(o.cg_rtol, 1e-4));
      const detail::LinearSolveReport r = detail::solve_linear_system(
          matrix, rhs, du, dof_handler, mapping, p.mesh.nodes.colwise().mean().transpose(), ok,
          /*spd=*/true);
      sol.solver = r.solver;
      sol.iterations += r.iterations;
    }
    sol.solve_s += seconds_since(t_solve);
    c.distribute(du);
    ++rep.newton_iterations;
    if (!std::isfinite(du.l2_norm())) return false;
    if (max_gap == 0 && du.linfty_norm() <= 1e-13 * size_scale) {
      u_owned += du;
      return true;
    }
    // Backtracking on the total potential Pi (dead loads: R = -grad Pi, and du descends when
    // the tangent is positive definite): the full step, halved while an element inverts, the
    // residual is not finite, or neither Pi satisfies Armijo's condition nor |R| decreases.
    // While Dirichlet values are still being applied, any admissible step is taken.
    const double slope = -(rhs * du);  // grad Pi . du (rhs: -R at u, before the trials)
    bool accepted = false;
    double alpha = 1;
    for (int cut = 0; cut <= 12 && !accepted; ++cut, alpha /= 2) {
      Vec trial = u_owned;
      trial.add(alpha, du);
      const PassInfo t = assemble(trial, s, homogeneous, false);
      if (t.min_J <= 0 || !(last.min_J <= 0)) last = t;  // keep an inversion for the message
      const double t_rel = t.free_norm / std::max({f_ext_norm, t.internal_norm, 1e-300});
      const bool armijo =
          t.potential <= cur.potential + 1e-4 * alpha * slope + 1e-12 * std::abs(cur.potential);
      if (t.finite && t.min_J > 0 &&
          (max_gap > 0 || armijo || t.free_norm < cur.free_norm || t_rel <= fs.newton_rtol)) {
        u_owned = trial;
        cur = t;
        accepted = true;
      } else {
        ++rep.line_search_cuts;
      }
    }
    if (!accepted) return false;
  }
  if (!(last.min_J <= 0)) last = cur;
  return false;
}

std::string FiniteStrainProblem::failure_message(const double s, const double increment,
                                                 const PassInfo& last,
                                                 const double last_rel) const {
  std::ostringstream m;
  m << where() << "finite strain (" << materials::law_name(fs.law) << "): no load increment "
    << "carries the load beyond load factor " << s << " (the increment to " << s + increment
    << " failed, and a smaller one would be below 2^-" << fs.max_halvings
    << " of the initial increment): ";
  if (last.min_J <= 0)
    m << "brick " << last.min_J_brick << " inverts (det F = " << last.min_J
      << " at the quadrature point (" << last.min_J_at[0] << ", " << last.min_J_at[1] << ", "
      << last.min_J_at[2] << "))";
  else if (!last.finite)
    m << "the residual is not finite";
  else
    m << "Newton did not converge (relative residual " << last_rel << " after "
      << fs.max_newton_iterations << " iterations, target " << fs.newton_rtol << ")";
  m << "; the load is beyond what the body carries, or the mesh too coarse for it";
  return m.str();
}

FiniteStrainSolution FiniteStrainProblem::run(const Eigen::MatrixX3d& pts,
                                              const std::string& vtu_path) {
  setup_system();
  assemble_loads();
  sol.setup_s = seconds_since(t_start);
  FiniteStrainSolution out;
  out.law = materials::law_name(fs.law);
  const double full = 1.0 / fs.load_steps;
  double s = 0, inc = full;
  PassInfo last, inverted;  // inverted: the attempts' worst det F since the last success
  std::vector<double> residuals;
  // Nested iteration: the full load at once from the coarser level's field (Dirichlet values
  // imposed); on failure, the load stepping from u = 0.
  if (fs.initial_guess && detail::interpolate_cellwise(*fs.initial_guess, dof_handler, u_owned)) {
    for (const auto& [dof, g] : setup.prescribed)
      if (owned.is_element(dof)) u_owned[dof] = g;
    u_owned.compress(VectorOperation::insert);
    LoadStepReport rep;
    if (newton(1.0, rep, last, residuals,
               std::min(fs.max_newton_iterations, fs.max_nested_iterations))) {
      rep.load_factor = rep.increment = 1;
      out.newton_iterations = rep.newton_iterations;
      out.steps.push_back(rep);
      out.from_initial_guess = true;
      s = 1;
    } else {
      out.newton_iterations = rep.newton_iterations;  // the failed attempt's work counts
      u_owned = 0;
    }
    if (talk)
      std::cerr << where() << "  from the Q" << fs.initial_guess->degree << " r"
                << fs.initial_guess->refinements << " solution: " << rep.newton_iterations
                << " Newton iterations, " << (s == 1 ? "converged" : "failed; load stepping")
                << "\n";
  }
  // The smallest increment tried: max_halvings halvings of the initial one.
  const double min_increment = std::ldexp(full, -fs.max_halvings) * (1 - 1e-12);
  int failures_here = 0;
  while (s < 1) {
    const double target = std::min(1.0, s + inc);
    const Vec saved = u_owned;
    LoadStepReport rep;
    if (newton(target, rep, last, residuals, fs.max_newton_iterations)) {
      rep.load_factor = target;
      rep.increment = target - s;
      rep.failures = failures_here;
      out.newton_iterations += rep.newton_iterations;
      out.steps.push_back(rep);
      if (talk)
        std::cerr << where() << "  load factor " << target << ": " << rep.newton_iterations
                  << " Newton iterations, residual " << rep.relative_residual << ", min det F "
                  << rep.min_J << "\n";
      s = target;
      failures_here = 0;
      inverted = PassInfo{};
      if (rep.newton_iterations <= 6) inc = std::min(2 * inc, full);
      continue;
    }
    u_owned = saved;
    ++out.failures;
    ++failures_here;
    if (last.min_J <= 0 || !(inverted.min_J <= 0)) inverted = last;
    if ((target - s) / 2 < min_increment)
      throw SolverError(
          failure_message(s, target - s, inverted, residuals.empty() ? -1 : residuals.back()));
    inc = (target - s) / 2;
    if (talk)
      std::cerr << where() << "  increment to load factor " << target << " failed"
                << (last.min_J <= 0 ? " (an element inverts)" : "") << "; halved to " << inc
                << "\n";
  }
  out.last_residuals = residuals;
  out.min_J = out.steps.back().min_J;
  sol.relative_residual = out.steps.back().relative_residual;
  const auto t_eval = Clock::now();
  Vec u_ghost(owned, relevant, comm);
  u_ghost = u_owned;
  if (fs.keep_field)
    out.field = detail::cellwise_field(dof_handler, u_ghost, o.degree, o.refinements);
  setup.sample(u_ghost, pts, sol);
  sol.evaluate_s = seconds_since(t_eval);
  if (!vtu_path.empty()) {
    const auto t_out = Clock::now();
    setup.write_vtu(u_ghost, DetFPostprocessor(), /*subdomain=*/false, vtu_path);  // u, det F
    sol.output_s = seconds_since(t_out);
  }
  sol.total_s = seconds_since(t_start);
  out.fem = std::move(sol);
  return out;
}

}  // namespace

FiniteStrainSolution solve_fem_finite_strain(const mesh::Problem& problem,
                                             const FemOptions& options,
                                             const FiniteStrainOptions& finite_strain,
                                             const Eigen::MatrixX3d& sample_points,
                                             const std::string& vtu_path) {
  detail::ensure_mpi();
  detail::check_input(problem, options, sample_points);
  const auto& f = finite_strain;
  if (f.load_steps < 1 || f.load_steps > 100000)
    throw InputError(where() + "finite strain: load_steps " + std::to_string(f.load_steps) +
                     " is not in [1, 100000]");
  if (f.max_halvings < 0 || f.max_halvings > 40)
    throw InputError(where() + "finite strain: max_halvings " + std::to_string(f.max_halvings) +
                     " is not in [0, 40]");
  if (f.max_nested_iterations < 1 || f.max_nested_iterations > 1000)
    throw InputError(where() + "finite strain: max_nested_iterations " +
                     std::to_string(f.max_nested_iterations) + " is not in [1, 1000]");
  if (f.max_newton_iterations < 1 || f.max_newton_iterations > 1000)
    throw InputError(where() + "finite strain: max_newton_iterations " +
                     std::to_string(f.max_newton_iterations) + " is not in [1, 1000]");
  if (!(f.newton_rtol > 0 && f.newton_rtol < 1))
    throw InputError(where() + "finite strain: newton_rtol must be in (0, 1), got " +
                     std::to_string(f.newton_rtol));
  return detail::translating_errors("deal.II/Trilinos failure (finite strain)", [&] {
    return FiniteStrainProblem(problem, options, finite_strain).run(sample_points, vtu_path);
  });
}

}  // namespace mssfem::fem_reference
