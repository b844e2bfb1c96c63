// The mass-spring models on deal.II's distributed mesh (mss_distributed.hpp): p4est partition of
// the bricks, Q1 vector DoFs, per-brick kernels assembled into Trilinos objects.
#include "mssfem/distributed/mss_distributed.hpp"

#include <Epetra_MultiVector.h>
#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/solver_gmres.h>
#include <deal.II/lac/sparsity_tools.h>
#include <deal.II/lac/trilinos_precondition.h>
#include <deal.II/lac/trilinos_sparse_matrix.h>
#include <deal.II/lac/trilinos_vector.h>
#include <deal.II/lac/vector.h>

#include <Teuchos_ParameterList.hpp>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <sstream>
#include <unordered_map>

#include "mssfem/mesh/error.hpp"
#include "pvtu_output.hpp"

namespace mssfem::distributed {
namespace {

using namespace dealii;
constexpr int dim = 3;
using Vector = TrilinosWrappers::MPI::Vector;
using Matrix = TrilinosWrappers::SparseMatrix;
using Dof = types::global_dof_index;

std::string where() {
  return "distributed MSS: ";
}

double peak_rss_mib() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;  // kB
  return 0;
}

/// The bricks as deal.II cells, their DoFs, and the per-brick model of the owned ones.
struct Discretisation {
  MPI_Comm comm = MPI_COMM_WORLD;
  parallel::distributed::Triangulation<dim> tria{MPI_COMM_WORLD};
  FESystem<dim> fe{FE_Q<dim>(1), dim};
  DoFHandler<dim> dofs;
  IndexSet owned, relevant;
  /// Owned bricks (local index l): their global index and DoFs in kernel order 3a + c.
  std::vector<int> brick;
  std::vector<std::array<Dof, 24>> brick_dofs;
  mss::BrickModel model;  ///< local brick l = model brick l
  /// The DoFs of every node of an owned brick (nodes of ghost bricks are not needed).
  std::unordered_map<int, std::array<Dof, 3>> dof_of_node;
  /// Per kernel slot 3a + c: the cell-local DoF index of deal.II's FESystem.
  std::array<unsigned, 24> local_of_slot{};

  Discretisation(const mesh::Problem& p, const BrickModelFactory& make_bricks) : dofs(tria) {
    mesh::validate(p);
    const auto& m = p.mesh;
    std::vector<Point<dim>> vertices(static_cast<size_t>(m.num_nodes()));
    for (int n = 0; n < m.num_nodes(); ++n)
      vertices[static_cast<size_t>(n)] = Point<dim>(m.nodes(n, 0), m.nodes(n, 1), m.nodes(n, 2));
    std::vector<CellData<dim>> cells(static_cast<size_t>(m.num_bricks()));
    for (int b = 0; b < m.num_bricks(); ++b)
      for (unsigned a = 0; a < 8; ++a)  // a = sx + 2 sy + 4 sz is deal.II's lexicographic order
        cells[static_cast<size_t>(b)].vertices[a] = static_cast<unsigned>(m.bricks(b, a));
    try {
      tria.create_triangulation(vertices, cells, SubCellData());
    } catch (const std::exception& e) {
      throw InputError(where() + "deal.II rejected the brick mesh: " + e.what());
    }
    dofs.distribute_dofs(fe);
    owned = dofs.locally_owned_dofs();
    DoFTools::extract_locally_relevant_dofs(dofs, relevant);
    for (unsigned i = 0; i < fe.n_dofs_per_cell(); ++i) {
      const auto [component, vertex] = fe.system_to_component_index(i);
      local_of_slot[3 * vertex + component] = i;
    }

    mesh::HexMesh mine;  // every node, the owned bricks
    mine.nodes = m.nodes;
    std::vector<Dof> local(fe.n_dofs_per_cell());
    for (const auto& cell : dofs.active_cell_iterators()) {
      if (!cell->is_locally_owned()) continue;
      const int b = cell->index();  // coarse cells keep the order they were given in
      for (unsigned a = 0; a < 8; ++a)
        if (cell->vertex_index(a) != static_cast<unsigned>(m.bricks(b, static_cast<int>(a))))
          throw SolverError(where() + "internal: cell " + std::to_string(b) +
                            " does not have the vertices of brick " + std::to_string(b));
      cell->get_dof_indices(local);
      std::array<Dof, 24> d{};
      for (unsigned s = 0; s < 24; ++s) d[s] = local[local_of_slot[s]];
      for (int a = 0; a < 8; ++a)
        dof_of_node[m.bricks(b, a)] = {d[3 * static_cast<unsigned>(a)],
                                       d[3 * static_cast<unsigned>(a) + 1],
                                       d[3 * static_cast<unsigned>(a) + 2]};
      brick.push_back(b);
      brick_dofs.push_back(d);
    }
    const auto nb = static_cast<Eigen::Index>(brick.size());
    mine.bricks.resize(nb, 8);
    if (m.sizes.rows() == m.num_bricks()) mine.sizes.resize(nb, 3);
    if (m.ijk.rows() == m.num_bricks()) mine.ijk.resize(nb, 3);
    for (Eigen::Index l = 0; l < nb; ++l) {
      const int b = brick[static_cast<size_t>(l)];
      mine.bricks.row(l) = m.bricks.row(b);
      if (mine.sizes.rows()) mine.sizes.row(l) = m.sizes.row(b);
      if (mine.ijk.rows()) mine.ijk.row(l) = m.ijk.row(b);
    }
    // The factory validates; an error on any rank stops all ranks with the same message.
    std::string error;
    try {
      model = make_bricks(mine);
    } catch (const std::exception& e) {
      error = e.what();
    }
    agree_on_error(error, "InputError");
  }

  /// Collective: when any rank has an error, every rank throws the first such message.
  void agree_on_error(const std::string& error, const char* kind) const {
    const std::vector<std::string> all = Utilities::MPI::all_gather(comm, error);
    for (const auto& e : all)
      if (!e.empty()) {
        if (std::string(kind) == "InputError") throw InputError(e);
        throw SolverError(e);
      }
  }

  /// Corner positions of local brick l: rest nodes plus the ghosted displacement u.
  mss::ElementPositions positions(const mesh::HexMesh& m, size_t l, const Vector& u) const {
    mss::ElementPositions xe;
    for (int a = 0; a < 8; ++a) {
      const int n = m.bricks(brick[l], a);
      for (int c = 0; c < 3; ++c)
        xe(c, a) = m.nodes(n, c) + u[brick_dofs[l][static_cast<size_t>(3 * a + c)]];
    }
    return xe;
  }

  /// Nodal vector (#N by 3, every rank) of a distributed one: owners fill, then a sum.
  Eigen::MatrixX3d gather(const mesh::HexMesh& m, const Vector& v) const {
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> out =
        Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>::Zero(m.num_nodes(), 3);
    for (const auto& [n, d] : dof_of_node)
      if (owned.is_element(d[0]))
        for (int c = 0; c < 3; ++c) out(n, c) = v[d[static_cast<size_t>(c)]];
    MPI_Allreduce(MPI_IN_PLACE, out.data(), static_cast<int>(out.size()), MPI_DOUBLE, MPI_SUM,
                  comm);
    return out;
  }
};

/// The Dirichlet DOFs this rank sees (nodes of owned bricks) with their values.
std::vector<std::pair<Dof, double>> dirichlet(const mesh::Problem& p, const Discretisation& d) {
  std::vector<std::pair<Dof, double>> out;
  for (const auto& [flat, value] : mesh::dirichlet_dofs(p)) {
    const auto it = d.dof_of_node.find(flat / 3);
    if (it != d.dof_of_node.end())
      out.emplace_back(it->second[static_cast<size_t>(flat % 3)], value);
  }
  return out;
}

/// The external loads as an owned vector (zero at Dirichlet DOFs).
Vector external_loads(const mesh::Problem& p, const Discretisation& d,
                      const AffineConstraints<double>& fixed) {
  const Eigen::MatrixX3d f = mesh::consistent_nodal_loads(p);
  Vector out(d.owned, d.comm);
  for (const auto& [n, dof] : d.dof_of_node)
    for (int c = 0; c < 3; ++c) {
      const Dof g = dof[static_cast<size_t>(c)];
      if (d.owned.is_element(g) && !fixed.is_constrained(g)) out[g] = f(n, c);
    }
  out.compress(VectorOperation::insert);
  return out;
}

/// R = forces(X + u) + s f_ext with zero rows at the Dirichlet DOFs; u ghosted.
void residual(const mesh::Problem& p, const Discretisation& d,
              const AffineConstraints<double>& fixed, const Vector& u_ghost, const Vector& f_ext,
              double s, Vector& R) {
  R = 0;
  dealii::Vector<double> cell(24);
  std::vector<Dof> idx(24);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const Eigen::Matrix<double, 3, 8> f =
        mss::brick_forces(d.model, static_cast<int>(l), d.positions(p.mesh, l, u_ghost));
    for (unsigned sl = 0; sl < 24; ++sl) {
      cell[sl] = f(sl % 3, sl / 3);
      idx[sl] = d.brick_dofs[l][sl];
    }
    fixed.distribute_local_to_global(cell, idx, R);
  }
  R.compress(VectorOperation::add);
  R.add(s, f_ext);
}

/// K = -d forces / dx with the Dirichlet rows and columns replaced by a diagonal entry.
void tangent(const mesh::Problem& p, const Discretisation& d,
             const AffineConstraints<double>& fixed, const Vector& u_ghost, Matrix& K) {
  K = 0;
  FullMatrix<double> cell(24, 24);
  std::vector<Dof> idx(24);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const mss::BrickTangent Kb =
        mss::brick_tangent(d.model, static_cast<int>(l), d.positions(p.mesh, l, u_ghost));
    for (unsigned r = 0; r < 24; ++r) {
      idx[r] = d.brick_dofs[l][r];
      for (unsigned c = 0; c < 24; ++c) cell(r, c) = Kb(r, c);
    }
    fixed.distribute_local_to_global(cell, idx, K);
  }
  K.compress(VectorOperation::add);
}

/// ML's near-null space at the owned DOFs (mode-major, owned-index order): 3 translations, 3
/// rotations about the mesh centre and, when asked and the mesh has lattice indices, the 3
/// hourglass fields.
std::vector<double> near_null_space(const mesh::Problem& p, const Discretisation& d, bool hourglass,
                                    int& count) {
  const auto& m = p.mesh;
  const Eigen::Vector3d centre =
      0.5 * (m.nodes.colwise().minCoeff() + m.nodes.colwise().maxCoeff()).transpose();
  // Lattice index of each node of an owned brick: its brick's ijk plus the corner's bits.
  std::unordered_map<int, Eigen::Vector3i> lattice;
  bool hg = hourglass && m.ijk.rows() == m.num_bricks();
  if (hg) {
    // The hourglass fields are near-null only for a model whose bricks do not resist them (the
    // 12-edge + 4-diagonal brick; not Van Gelder's tetrahedra): checked at rest on one brick of
    // every rank that has one, and agreed by all.
    int zero_energy = 1;
    if (!d.brick.empty()) {
      const int b = d.brick[0];
      mss::ElementPositions xe;
      Eigen::Matrix<double, 24, 3> z;
      for (int a = 0; a < 8; ++a) {
        xe.col(a) = m.nodes.row(m.bricks(b, a)).transpose();
        const Eigen::Vector3i q =
            m.ijk.row(b).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
        z.middleRows<3>(3 * a) = near_null_modes(Eigen::Vector3d::Zero(), q).rightCols<3>();
      }
      const mss::BrickTangent K = mss::brick_tangent(d.model, 0, xe);
      zero_energy = (K * z).norm() <= 1e-12 * K.norm() * z.norm() ? 1 : 0;
    }
    hg = Utilities::MPI::min(zero_energy, d.comm) == 1;
  }
  if (hg)
    for (size_t l = 0; l < d.brick.size(); ++l)
      for (int a = 0; a < 8; ++a)
        lattice[m.bricks(d.brick[l], a)] =
            m.ijk.row(d.brick[l]).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
  count = hg ? 9 : 6;
  const size_t n_local = d.owned.n_elements();
  std::vector<double> modes(static_cast<size_t>(count) * n_local, 0.0);
  for (const auto& [n, dof] : d.dof_of_node) {
    if (!d.owned.is_element(dof[0])) continue;
    const Eigen::Matrix<double, 3, 9> z = near_null_modes(
        m.nodes.row(n).transpose() - centre, hg ? lattice.at(n) : Eigen::Vector3i::Zero());
    for (size_t c = 0; c < 3; ++c) {
      const size_t k = d.owned.index_within_set(dof[c]);
      for (size_t j = 0; j < static_cast<size_t>(count); ++j)
        modes[j * n_local + k] = z(static_cast<Eigen::Index>(c), static_cast<Eigen::Index>(j));
    }
  }
  return modes;
}

}  // namespace

Eigen::Matrix<double, 3, 9> near_null_modes(const Eigen::Vector3d& X, const Eigen::Vector3i& q) {
  Eigen::Matrix<double, 3, 9> z = Eigen::Matrix<double, 3, 9>::Zero();
  z.leftCols<3>().setIdentity();  // translations
  z.col(3) << 0, -X.z(), X.y();   // rotation about x
  z.col(4) << X.z(), 0, -X.x();   // about y
  z.col(5) << -X.y(), X.x(), 0;   // about z
  for (int c = 0; c < 3; ++c)     // u_c = (-1)^(sum of the other two indices)
    z(c, 6 + c) = ((q((c + 1) % 3) + q((c + 2) % 3)) & 1) ? -1.0 : 1.0;
  return z;
}

DistributedStaticResult solve_static(const mesh::Problem& problem,
                                     const BrickModelFactory& make_bricks,
                                     const DistributedOptions& o) {
  if (o.load_steps < 1 || !(o.rtol > 0) || o.max_newton < 1 || !(o.gmres_rtol > 0) ||
      o.gmres_restart < 1 || o.max_gmres < 1 || o.smoother_sweeps < 1)
    throw InputError(where() +
                     "options out of range: load_steps, max_newton, gmres_restart, max_gmres "
                     "and smoother_sweeps must be >= 1, rtol and gmres_rtol > 0");
  const auto t0 = std::chrono::steady_clock::now();
  Discretisation d(problem, make_bricks);
  const auto fixed_values = dirichlet(problem, d);
  AffineConstraints<double> fixed(d.relevant);
  for (const auto& [dof, value] : fixed_values) fixed.add_line(dof);
  fixed.close();
  double t_assembly = 0, t_amg = 0, t_gmres = 0;
  auto t_mark = std::chrono::steady_clock::now();
  const auto lap = [&t_mark](double& acc) {
    const auto now = std::chrono::steady_clock::now();
    acc += std::chrono::duration<double>(now - t_mark).count();
    t_mark = now;
  };

  Matrix K;
  {
    DynamicSparsityPattern dsp(d.relevant);
    DoFTools::make_sparsity_pattern(d.dofs, dsp, fixed, false);
    SparsityTools::distribute_sparsity_pattern(dsp, d.owned, d.comm, d.relevant);
    K.reinit(d.owned, d.owned, dsp, d.comm);
  }  // the pattern's memory is released

  const Vector f_ext = external_loads(problem, d, fixed);
  Vector u(d.owned, d.comm), u_ghost(d.owned, d.relevant, d.comm), R(d.owned, d.comm),
      du(d.owned, d.comm), trial(d.owned, d.comm);
  DistributedStaticResult res;
  res.ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(d.comm));
  res.dofs = static_cast<long long>(d.dofs.n_dofs());
  const std::vector<double> modes =
      near_null_space(problem, d, o.hourglass_modes, res.near_null_space);

  const double setup = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  t_mark = std::chrono::steady_clock::now();
  // |R(uu)| into `out`; a non-finite one is an error, or infinity for a trial step.
  auto eval = [&](const Vector& uu, double s, Vector& out, bool trial_step = false) {
    u_ghost = uu;
    residual(problem, d, fixed, u_ghost, f_ext, s, out);
    lap(t_assembly);
    const double r = out.l2_norm();
    if (std::isfinite(r)) return r;
    if (trial_step) return std::numeric_limits<double>::infinity();
    throw SolverError(where() + "the residual is not finite (a brick collapsed or inverted?)");
  };
  struct Watch {  // the point before a step taken under the watchdog, and that step
    Vector u, du;
    double r;
  };
  std::optional<Watch> watch;

  std::unique_ptr<TrilinosWrappers::PreconditionAMG> amg;
  int last_its = 0;
  double rate_at_build = 0, last_rate = 0;
  bool just_built = false;
  const auto build_amg = [&] {
    lap(t_assembly);
    TrilinosWrappers::PreconditionAMG::AdditionalData data;
    data.elliptic = true;
    data.n_cycles = 1;
    data.aggregation_threshold = 1e-4;
    data.smoother_sweeps = static_cast<unsigned>(o.smoother_sweeps);
    data.smoother_type = o.smoother.c_str();
    data.coarse_type = "Amesos-KLU";
    data.output_details = false;
    Teuchos::ParameterList list;
    std::unique_ptr<Epetra_MultiVector> unused_modes;
    data.set_parameters(list, unused_modes, K);
    list.set("PDE equations", 3);
    // Plain aggregation (no prolongator smoothing) unless asked: measured at 64^3 bricks on 2
    // ranks, 32.6 s and 4.0 GiB against 37.5 s and 6.4 GiB smoothed (docs/performance.md).
    if (!o.smoothed_aggregation) list.set("aggregation: damping factor", 0.0);
    list.set("null space: type", "pre-computed");
    list.set("null space: dimension", res.near_null_space);
    list.set("null space: vectors", const_cast<double*>(modes.data()));
    amg.reset();  // the old hierarchy's memory first
    amg = std::make_unique<TrilinosWrappers::PreconditionAMG>();
    amg->initialize(K, list);
    ++res.preconditioner_builds;
    just_built = true;
    lap(t_amg);
  };
  for (int step = 1; step <= o.load_steps; ++step) {
    const double s = static_cast<double>(step) / o.load_steps;
    d.model.load_scale = s;
    for (const auto& [dof, value] : fixed_values)
      if (d.owned.is_element(dof)) u[dof] = s * value;  // Dirichlet lift of this step
    u.compress(VectorOperation::insert);
    double r = eval(u, s, R);
    const double ref = s * f_ext.l2_norm() + r;
    int it = 0;
    double eta = o.gmres_forcing_start, r_previous = r;
    while (r > o.rtol * ref) {
      if (it++ == o.max_newton) {
        std::ostringstream os;
        os << where() << "Newton did not converge in " << o.max_newton
           << " iterations at load step " << step << " of " << o.load_steps << " (|R| = " << r
           << " N, target " << o.rtol * ref << " N); try more load steps";
        throw SolverError(os.str());
      }
      u_ghost = u;
      tangent(problem, d, fixed, u_ghost, K);
      lap(t_assembly);
      // ML's hierarchy is kept across Newton steps (and load steps) while GMRES needs at most
      // o.amg_reuse_growth times the iterations per decade it needed right after the hierarchy
      // was built; beyond that, or when GMRES fails with a kept one, it is rebuilt from this
      // tangent.
      const bool rebuild =
          !amg || o.amg_reuse_growth <= 1 || last_rate > o.amg_reuse_growth * rate_at_build;
      if (rebuild) build_amg();
      bool just_rebuilt = rebuild;
      double tol = o.gmres_rtol;
      if (o.gmres_forcing_start > 0) {  // Eisenstat-Walker (as mss::solve_static)
        if (it > 1) {
          const double ratio = r / r_previous, prev = eta;
          eta = 0.9 * ratio * ratio;
          if (0.9 * prev * prev > 0.1) eta = std::max(eta, 0.9 * prev * prev);
        }
        eta = std::min(eta, 0.1);
        tol = std::max({eta, 0.5 * o.rtol * ref / r, o.gmres_rtol});
      }
      SolverControl control(static_cast<unsigned>(o.max_gmres), tol * r);
      SolverGMRES<Vector>::AdditionalData gd(static_cast<unsigned>(o.gmres_restart) + 2, true);
      du = 0;
      bool solved = false;
      for (int attempt = 0; !solved; ++attempt) {
        try {
          SolverGMRES<Vector> gmres(control, gd);
          gmres.solve(K, du, R, *amg);
          solved = true;
        } catch (const SolverControl::NoConvergence& e) {
          if (attempt == 0 && !rebuild) {  // a kept hierarchy: rebuild it and try once more
            build_amg();
            just_rebuilt = true;
            du = 0;
            continue;
          }
          std::ostringstream os;
          os << where() << "GMRES did not converge in " << o.max_gmres << " iterations (relative "
             << "residual " << e.last_residual / r << ", target " << tol << ", " << res.dofs
             << " DOFs)";
          throw SolverError(os.str());
        }
      }
      last_its = static_cast<int>(control.last_step());
      // Iterations per decade of residual reduction (Eisenstat-Walker changes the tolerance).
      last_rate = std::max(last_its, 1) / std::max(1.0, -std::log10(tol));
      if (just_built) rate_at_build = std::max(last_rate, 1.0);
      just_built = false;
      lap(t_gmres);
      res.gmres_per_step.push_back(last_its);
      // The full step under the watchdog, as mss::solve_static's (Chamberlain, Powell,
      // Lemarechal and Pedersen 1982): accepted on sufficient decrease against the watched point
      // if any, or as the first step of a load step raising |R| at most watchdog_growth times
      // (then watched); else, or when the next full step does not improve on the watched point
      // (then restored), backtracking by halving (at most 10 times).
      trial = u;
      trial.add(1.0, du);
      double alpha = 1, r_new = eval(trial, s, R, true);
      bool watched = false, accepted = r_new <= (1 - 1e-4) * (watch ? watch->r : r);
      if (accepted) {
        watch.reset();
      } else if (watch) {
        u = watch->u;
        du = watch->du;
        r = watch->r;
        watch.reset();
      } else if (o.watchdog_growth > 1 && it == 1 && std::isfinite(r_new) &&
                 r_new <= o.watchdog_growth * r) {
        watch = Watch{u, du, r};
        accepted = watched = true;
      }
      for (int halving = 1; !accepted && halving <= 10; ++halving) {
        alpha /= 2;
        trial = u;
        trial.add(alpha, du);
        r_new = eval(trial, s, R, true);
        accepted = r_new < (1 - 1e-4 * alpha) * r;
      }
      ++res.newton_iterations;
      if (!watched && !(r_new < r)) {
        // No decrease along the Newton direction: the residual is at its round-off floor when
        // it is already small, else Newton has stalled.
        if (r <= 1e-8 * ref) break;
        std::ostringstream os;
        os << where() << "Newton stalled at load step " << step << " of " << o.load_steps
           << " (|R| = " << r << " N after " << it << " iterations, target " << o.rtol * ref
           << " N); try more load steps";
        throw SolverError(os.str());
      }
      u = trial;
      r_previous = r;
      r = r_new;
      if (o.on_step && Utilities::MPI::this_mpi_process(d.comm) == 0) {
        std::ostringstream os;
        os << "load step " << step << ", Newton " << it << ": |R| = " << r << " N, GMRES "
           << last_its << (just_rebuilt ? " (new ML hierarchy)" : "") << ", step " << alpha << ", "
           << std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() << " s";
        o.on_step(os.str());
      }
    }
    res.residual = r;
  }
  u_ghost = u;
  res.u = d.gather(problem.mesh, u_ghost);
  res.seconds = Utilities::MPI::max(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), d.comm);
  res.setup_seconds = Utilities::MPI::max(setup, d.comm);
  res.assembly_seconds = Utilities::MPI::max(t_assembly, d.comm);
  res.preconditioner_seconds = Utilities::MPI::max(t_amg, d.comm);
  res.gmres_seconds = Utilities::MPI::max(t_gmres, d.comm);
  res.peak_rss_mib = Utilities::MPI::max(peak_rss_mib(), d.comm);
  res.peak_rss_mib_sum = Utilities::MPI::sum(peak_rss_mib(), d.comm);
  if (!o.pvtu_name.empty())  // not timed
    res.pvtu_files = write_pvtu(d.dofs, u_ghost, o.pvtu_directory, o.pvtu_name, d.comm);
  return res;
}

DistributedExplicitResult simulate_explicit(const mesh::Problem& problem,
                                            const BrickModelFactory& make_bricks, double dt,
                                            int steps) {
  if (!(dt > 0) || !std::isfinite(dt) || steps < 0)
    throw InputError(where() + "explicit run needs dt > 0 (got " + std::to_string(dt) +
                     " s) and steps >= 0 (got " + std::to_string(steps) + ")");
  if (!(problem.material.rho > 0))
    throw InputError(where() + "explicit dynamics needs a density rho > 0 (got " +
                     std::to_string(problem.material.rho) + " kg/m^3)");
  Discretisation d(problem, make_bricks);
  const auto fixed_values = dirichlet(problem, d);
  AffineConstraints<double> fixed(d.relevant);
  for (const auto& [dof, value] : fixed_values) fixed.add_line(dof);
  fixed.close();
  const Vector f_ext = external_loads(problem, d, fixed);

  // Lumped masses rho V0 / 8 per brick corner (mss::lumped_masses), inverted at the free DOFs.
  Vector minv(d.owned, d.comm);
  for (size_t l = 0; l < d.brick.size(); ++l) {
    const double mb = problem.material.rho * mesh::brick_volume(problem.mesh, d.brick[l]) / 8;
    const std::vector<Dof> idx(d.brick_dofs[l].begin(), d.brick_dofs[l].end());
    const std::vector<double> share(24, mb);
    minv.add(idx, share);  // entries of other ranks too: summed by compress(add)
  }
  minv.compress(VectorOperation::add);
  for (const auto g : d.owned) {
    if (fixed.is_constrained(g)) continue;
    if (!(minv[g] > 0))
      throw InputError(where() + "free DOF " + std::to_string(g) + " has no mass");
    minv[g] = 1.0 / minv[g];
  }
  minv.compress(VectorOperation::insert);

  Vector u(d.owned, d.comm), v(d.owned, d.comm), a(d.owned, d.comm),
      u_ghost(d.owned, d.relevant, d.comm);
  for (const auto& [dof, value] : fixed_values)
    if (d.owned.is_element(dof)) u[dof] = value;  // held at X + u_D
  u.compress(VectorOperation::insert);
  auto accel = [&] {  // a = M^-1 (forces(X + u) + f_ext), 0 at the Dirichlet DOFs
    u_ghost = u;
    residual(problem, d, fixed, u_ghost, f_ext, 1.0, a);
    a.scale(minv);
    if (!std::isfinite(a.l2_norm()))
      throw SolverError(where() + "the explicit state is not finite (dt above the stable step?)");
  };
  const auto t0 = std::chrono::steady_clock::now();
  accel();
  for (int n = 0; n < steps; ++n) {  // velocity Verlet, as mss::simulate
    v.add(0.5 * dt, a);
    u.add(dt, v);
    accel();
    v.add(0.5 * dt, a);
  }
  DistributedExplicitResult res;
  res.seconds = Utilities::MPI::max(
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), d.comm);
  res.steps = steps;
  res.time = steps * dt;
  res.ranks = static_cast<int>(Utilities::MPI::n_mpi_processes(d.comm));
  u_ghost = u;
  res.u = d.gather(problem.mesh, u_ghost);
  Vector v_ghost(d.owned, d.relevant, d.comm);
  v_ghost = v;
  res.v = d.gather(problem.mesh, v_ghost);
  return res;
}

}  // namespace mssfem::distributed
