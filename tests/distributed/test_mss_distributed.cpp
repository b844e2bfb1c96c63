// Run under mpirun (1 and 2 ranks): the distributed MSS solves equal the serial ones. Each rank
// also solves the same problem alone with the serial solver (mss::solve_static, mss::simulate),
// so the 1-rank and 2-rank runs are each compared with the same serial numbers.
//  - Static: the cantilever (tip load, ~5 % of its length) and the L-shape (voxel mask, top face
//    pushed down), Baudet with the `deformation` rule and springs only: max |u_dist - u_serial|
//    <= 1e-10 max |u| (both Newton solves converged to |R| <= 1e-12 of the load scale).
//  - Explicit: 100 velocity-Verlet steps of the full model: displacements and velocities agree
//    to 1e-12 of their largest entry (only the summation order differs).
//    Van Gelder's springs (6 tetrahedra per brick) on the cantilever likewise.
//  - The near-null space (6 rigid modes, 3 hourglass fields) is annihilated by the unconstrained
//    rest tangent: |K z| <= 1e-12 |K| |z| for each vector, for both Baudet variants.
//  - The .pvtu output, read back with VTK's parallel reader: every brick once, every rank's
//    part, and at every point the displacement of the node there to 1e-6 max |u| (VTK's Float32
//    rounds to 6e-8 relative).
// Exit code 0 on success on all ranks.
#include <mpi.h>
#include <unistd.h>
#include <vtkDataArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLPUnstructuredGridReader.h>

#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "mssfem/distributed/mss_distributed.hpp"
#include "mssfem/fem_reference/fem_reference.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace dist = mssfem::distributed;
namespace mesh = mssfem::mesh;
namespace mss = mssfem::mss;

namespace {

int rank = 0;
int failures = 0;

void check(bool ok, const char* what, double value, double limit) {
  if (rank == 0)
    std::printf("%-58s %10.3e (limit %.0e) %s\n", what, value, limit, ok ? "ok" : "FAIL");
  if (!ok) ++failures;
}

mesh::Problem cantilever() {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::box_grid({0, 0, 0}, {4, 1, 1}, {8, 2, 2}));
  p.material = {1000.0, 0.3, 1.0};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.sets["tip"] = mesh::faces_on_plane(p.mesh, 0, 4.0);
  p.dirichlet.push_back({"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back({"tip", mesh::traction_for_resultant(p, "tip", {0, 0, -2.0})});
  return p;
}

mesh::Problem l_shape() {
  mesh::Problem p;
  p.mesh = mesh::build_hex_mesh(mesh::l_shape_grid({0, 0, 0}, {4, 4, 2}, 2.0, 2.0, {4, 4, 2}));
  p.material = {1000.0, 0.25, 1.0};
  p.sets["base"] = mesh::faces_on_plane(p.mesh, 2, 0.0);
  p.sets["top"] = mesh::faces_on_plane(p.mesh, 2, 2.0);
  p.dirichlet.push_back({"base", {true, true, true}, Eigen::Vector3d::Zero()});
  p.dirichlet.push_back({"top", {false, false, true}, Eigen::Vector3d(0, 0, -0.05)});
  return p;
}

mss::ModelOptions baudet(mss::CorrectiveRule rule) {
  mss::ModelOptions o;
  o.rule = rule;
  return o;
}

dist::BrickModelFactory factory(const mesh::Problem& p, const mss::ModelOptions& o) {
  return [&p, o](const mesh::HexMesh& m) { return mss::make_brick_model(m, p.material, o); };
}

double rel(const Eigen::MatrixX3d& a, const Eigen::MatrixX3d& b) {
  return (a - b).cwiseAbs().maxCoeff() / b.cwiseAbs().maxCoeff();
}

void static_case(const char* name, const mesh::Problem& p, const mss::ModelOptions& o,
                 int expected_modes) {
  mss::StaticOptions so;
  so.rtol = 1e-12;
  const auto serial = mss::solve_static(p, o, so);
  dist::DistributedOptions d;
  d.rtol = 1e-12;
  const auto r = dist::solve_static(p, factory(p, o), d);
  char what[128];
  int gmres = 0;
  for (int g : r.gmres_per_step) gmres += g;
  std::snprintf(what, sizeof what, "static %s, %s: max|du|/max|u| (%d Newton, %d GMRES, %d modes)",
                name,
                o.kind == mss::ModelKind::vangelder ? "vangelder" : mss::to_string(o.rule).c_str(),
                r.newton_iterations, gmres, r.near_null_space);
  check(rel(r.u, serial.displacements) <= 1e-10, what, rel(r.u, serial.displacements), 1e-10);
  // The hourglass fields join ML's near-null space only for the Baudet brick (zero energy).
  check(r.near_null_space == expected_modes, "  near-null space vectors given to ML",
        r.near_null_space, expected_modes);
}

void explicit_case(const mesh::Problem& p) {
  const mss::ModelOptions o = baudet(mss::CorrectiveRule::deformation);
  auto model = mss::make_model(p.mesh, p.material, o);
  const Eigen::VectorXd f = mss::flatten(mesh::consistent_nodal_loads(p));
  const auto fixed = mesh::dirichlet_dofs(p);
  mss::DynamicsOptions dyn;
  dyn.integrator = mss::Integrator::velocity_verlet;
  dyn.steps = 100;
  std::vector<int> fixed_dofs;
  for (const auto& [dof, value] : fixed) fixed_dofs.push_back(dof);
  dyn.dt = 0.5 * mss::stable_time_step(*model, fixed_dofs);
  const auto serial = mss::simulate(*model, mss::DynamicsProblem::held(fixed, f), dyn);
  const auto r = dist::simulate_explicit(p, factory(p, o), dyn.dt, dyn.steps);
  const Eigen::MatrixX3d u_s = mss::unflatten(serial.x - model->rest_positions());
  const Eigen::MatrixX3d v_s = mss::unflatten(serial.v);
  check(rel(r.u, u_s) <= 1e-12, "explicit 100 Verlet steps: max|du| / max|u|", rel(r.u, u_s),
        1e-12);
  check(rel(r.v, v_s) <= 1e-12, "explicit 100 Verlet steps: max|dv| / max|v|", rel(r.v, v_s),
        1e-12);
}

void null_space_case(const mesh::Problem& p, mss::CorrectiveRule rule) {
  const auto model = mss::make_model(p.mesh, p.material, baudet(rule));
  const Eigen::MatrixXd K = Eigen::MatrixXd(model->tangent(model->rest_positions()));
  const Eigen::Vector3d centre =
      0.5 * (p.mesh.nodes.colwise().minCoeff() + p.mesh.nodes.colwise().maxCoeff()).transpose();
  Eigen::MatrixXd Z(K.rows(), 9);
  for (int b = 0; b < p.mesh.num_bricks(); ++b)
    for (int a = 0; a < 8; ++a) {
      const int n = p.mesh.bricks(b, a);
      const Eigen::Vector3i q =
          p.mesh.ijk.row(b).transpose() + Eigen::Vector3i(a & 1, (a >> 1) & 1, (a >> 2) & 1);
      Z.middleRows<3>(3 * n) = dist::near_null_modes(p.mesh.nodes.row(n).transpose() - centre, q);
    }
  double worst = 0;
  for (int j = 0; j < 9; ++j)
    worst = std::max(worst, (K * Z.col(j)).norm() / (K.norm() * Z.col(j).norm()));
  char what[128];
  std::snprintf(what, sizeof what, "near-null space, %s: max_j |K z_j| / (|K| |z_j|)",
                mss::to_string(rule).c_str());
  check(worst <= 1e-12, what, worst, 1e-12);
}

void pvtu_case(const mesh::Problem& p, int ranks) {
  const mss::ModelOptions o = baudet(mss::CorrectiveRule::deformation);
  dist::DistributedOptions d;
  d.pvtu_directory =
      (std::filesystem::temp_directory_path() / ("mssfem-pvtu-test-" + std::to_string(::getpid())))
          .string();  // rank 0's is used
  d.pvtu_name = "cantilever";
  if (rank == 0) std::filesystem::create_directories(d.pvtu_directory);
  const auto r = dist::solve_static(p, factory(p, o), d);
  if (rank != 0) return;
  const std::string dir = d.pvtu_directory;
  check(r.pvtu_files.size() == static_cast<size_t>(ranks) + 1, "pvtu: index and one piece per rank",
        static_cast<double>(r.pvtu_files.size()), ranks + 1);
  vtkNew<vtkXMLPUnstructuredGridReader> reader;
  reader->SetFileName((dir + "/" + r.pvtu_files.front()).c_str());
  reader->Update();
  vtkUnstructuredGrid* g = reader->GetOutput();
  check(g->GetNumberOfCells() == p.mesh.num_bricks(), "pvtu: cells read back = bricks",
        static_cast<double>(g->GetNumberOfCells()), p.mesh.num_bricks());
  std::map<std::array<long, 3>, int> node_at;  // the node at each point, by rounded coordinates
  const auto key = [](const double* x) {
    return std::array<long, 3>{std::lround(x[0] * 1e6), std::lround(x[1] * 1e6),
                               std::lround(x[2] * 1e6)};
  };
  for (int n = 0; n < p.mesh.num_nodes(); ++n) {
    const Eigen::Vector3d x = p.mesh.nodes.row(n).transpose();
    node_at[key(x.data())] = n;
  }
  vtkDataArray* u = g->GetPointData()->GetArray("displacement");
  vtkDataArray* owner = g->GetPointData()->GetArray("rank");  // DataOut writes cell data per point
  double worst = u && owner ? 0 : 1e300;
  for (vtkIdType i = 0; u && owner && i < g->GetNumberOfPoints(); ++i) {
    double x[3], v[3];
    g->GetPoint(i, x);
    u->GetTuple(i, v);
    const auto it = node_at.find(key(x));
    if (it == node_at.end()) {
      worst = 1e300;
      break;
    }
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(v[c] - r.u(it->second, c)));
  }
  worst /= r.u.cwiseAbs().maxCoeff();
  check(worst <= 1e-6, "pvtu: max|u_file - u| / max|u| at every point", worst, 1e-6);
  std::set<int> owners;
  for (vtkIdType i = 0; owner && i < g->GetNumberOfPoints(); ++i)
    owners.insert(static_cast<int>(owner->GetTuple1(i)));
  check(static_cast<int>(owners.size()) == ranks, "pvtu: ranks that own cells",
        static_cast<double>(owners.size()), ranks);
  std::filesystem::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv) {
  mssfem::fem_reference::MpiSession session(argc, argv);
  rank = mssfem::fem_reference::mpi_rank();
  try {
    const mesh::Problem c = cantilever(), l = l_shape();
    for (auto rule : {mss::CorrectiveRule::deformation, mss::CorrectiveRule::none}) {
      static_case("cantilever 8x2x2", c, baudet(rule), 9);
      static_case("L-shape 4x4x2", l, baudet(rule), 9);
      null_space_case(c, rule);
    }
    mss::ModelOptions vg;
    vg.kind = mss::ModelKind::vangelder;
    static_case("cantilever 8x2x2", c, vg, 6);
    explicit_case(c);
    pvtu_case(c, mssfem::fem_reference::mpi_size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "rank %d: %s\n", rank, e.what());
    ++failures;
  }
  int total = 0;
  MPI_Allreduce(&failures, &total, 1, MPI_INT, MPI_SUM, MPI_COMM_WORLD);
  return total == 0 ? 0 : 1;
}
