// The verification problems (verification.hpp): meshes, loads and measured quantities.
#include <Eigen/Geometry>
#include <cmath>

#include "mssfem/experiments/drivers/verification.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/mapped_block.hpp"

namespace mssfem::experiments {
namespace {

// Wave numbers and phases of the manufactured field, component i (row) along axis d (column).
const double kK[3][3] = {{2.1, 1.7, 2.5}, {1.9, 2.6, 1.5}, {2.3, 1.4, 2.0}};
const double kPhi[3][3] = {{0.3, 0.8, 0.5}, {0.6, 0.2, 0.9}, {0.4, 0.7, 0.1}};

// d^order/dx^order of sin(k x + phi).
double dsin(double k, double phi, double x, int order) {
  const double a = k * x + phi;
  switch (order) {
    case 0:
      return std::sin(a);
    case 1:
      return k * std::cos(a);
    default:
      return -k * k * std::sin(a);
  }
}

// Every boundary face of the mesh as the set "boundary".
void add_boundary_set(mesh::Problem& p) {
  p.sets["boundary"] = mesh::faces_where(p.mesh, [](const Eigen::Vector3d&) { return true; });
}

}  // namespace

Eigen::Vector3d ManufacturedSolution::displacement(const Eigen::Vector3d& x) const {
  Eigen::Vector3d u;
  for (int i = 0; i < 3; ++i) {
    u(i) = amplitude;
    for (int d = 0; d < 3; ++d) u(i) *= dsin(kK[i][d], kPhi[i][d], x(d), 0);
  }
  return u;
}

std::array<Eigen::Matrix3d, 3> ManufacturedSolution::hessians(const Eigen::Vector3d& x) const {
  std::array<Eigen::Matrix3d, 3> H;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int l = 0; l < 3; ++l) {
        double v = amplitude;
        for (int d = 0; d < 3; ++d) v *= dsin(kK[i][d], kPhi[i][d], x(d), (d == j) + (d == l));
        H[static_cast<size_t>(i)](j, l) = v;
      }
  return H;
}

Eigen::Vector3d ManufacturedSolution::body_force(const Eigen::Vector3d& x) const {
  const double lambda = material.lambda(), mu = material.mu();
  const std::array<Eigen::Matrix3d, 3> H = hessians(x);
  Eigen::Vector3d b;
  for (int i = 0; i < 3; ++i) {
    double grad_div = 0;  // d/dx_i sum_l du_l/dx_l
    for (int l = 0; l < 3; ++l) grad_div += H[static_cast<size_t>(l)](l, i);
    b(i) = -((lambda + mu) * grad_div + mu * H[static_cast<size_t>(i)].trace());
  }
  return b;
}

mesh::Problem manufactured_problem(const ManufacturedSolution& s, int n) {
  mesh::Problem p;
  p.mesh = mesh::mapped_block((mesh::BlockCorners() << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0, 0, 1,
                               1, 0, 1, 0, 1, 1, 1, 1, 1)
                                  .finished(),
                              {n, n, n});
  p.material = s.material;
  add_boundary_set(p);
  mesh::Dirichlet d;
  d.set = "boundary";
  d.field = [s](const Eigen::Vector3d& x) { return s.displacement(x); };
  p.dirichlet.push_back(d);
  p.body_force = [s](const Eigen::Vector3d& x) { return s.body_force(x); };
  return p;
}

// ---- Patch tests -----------------------------------------------------------------------------

std::string patch_name(PatchKind k) {
  return k == PatchKind::boxes ? "boxes" : "distorted";
}

Eigen::Matrix3d patch_strain(int state) {
  if (state < 0 || state > 5)
    throw InputError("patch test: strain state " + std::to_string(state) + " (0..5)");
  Eigen::Matrix3d eps = Eigen::Matrix3d::Zero();
  if (state < 3) {
    eps(state, state) = kPatchStrain;
  } else {
    const int i = state - 3, j = (state - 2) % 3;  // xy, yz, zx; engineering shear gamma
    eps(i, j) = eps(j, i) = 0.5 * kPatchStrain;
  }
  return eps;
}

std::string strain_name(int state) {
  static const char* names[6] = {"xx", "yy", "zz", "xy", "yz", "zx"};
  return names[state];
}

mesh::Problem patch_problem(PatchKind k, int state) {
  const Eigen::Matrix3d eps = patch_strain(state);
  mesh::Problem p;
  if (k == PatchKind::boxes) {
    const double planes[3][3] = {{0, 0.4, 1}, {0, 0.55, 1}, {0, 0.35, 1}};
    p.mesh = mesh::structured_grid({2, 2, 2}, [&](int i, int j, int kk) {
      return Eigen::Vector3d(planes[0][i], planes[1][j], planes[2][kk]);
    });
  } else {
    p.mesh = mesh::structured_grid({2, 2, 2}, [](int i, int j, int kk) {
      if (i == 1 && j == 1 && kk == 1) return Eigen::Vector3d(0.41, 0.58, 0.37);
      return Eigen::Vector3d(0.5 * i, 0.5 * j, 0.5 * kk);
    });
  }
  p.material = {1000.0, 0.3, 0.0};
  add_boundary_set(p);
  mesh::Dirichlet d;
  d.set = "boundary";
  d.field = [eps](const Eigen::Vector3d& x) -> Eigen::Vector3d { return eps * x; };
  p.dirichlet.push_back(d);
  return p;
}

// ---- MacNeal-Harder --------------------------------------------------------------------------

std::string mh_shape_name(MhShape s) {
  switch (s) {
    case MhShape::rectangular:
      return "rectangular";
    case MhShape::trapezoidal:
      return "trapezoidal";
    case MhShape::parallelogram:
      return "parallelogram";
    default:
      return "cubic";
  }
}

std::string mh_load_name(MhLoad l) {
  switch (l) {
    case MhLoad::extension:
      return "extension";
    case MhLoad::in_plane_shear:
      return "in-plane shear";
    case MhLoad::out_of_plane_shear:
      return "out-of-plane shear";
    default:
      return "twist";
  }
}

double mh_theory(MhLoad l) {
  switch (l) {
    case MhLoad::extension:
      return 3.0e-5;
    case MhLoad::in_plane_shear:
      return 0.1081;
    case MhLoad::out_of_plane_shear:
      return 0.4321;
    default:
      return 0.03208;
  }
}

mesh::Problem macneal_harder_problem(MhShape s, MhLoad l) {
  mesh::Problem p;
  if (s == MhShape::cubic) {
    p.mesh = mesh::structured_grid(
        {60, 2, 1}, [](int i, int j, int k) { return Eigen::Vector3d(0.1 * i, 0.1 * j, 0.1 * k); });
  } else {
    // Station i's cross face runs from x = i - d_i (y = 0) to x = i + d_i (y = 0.2).
    const double d_trap[7] = {0, 0.1, -0.1, 0.1, -0.1, 0.1, 0};
    p.mesh = mesh::structured_grid({6, 1, 1}, [&](int i, int j, int k) {
      const double d = s == MhShape::rectangular   ? 0.0
                       : s == MhShape::trapezoidal ? d_trap[i]
                                                   : 0.1;
      return Eigen::Vector3d(i + (j == 0 ? -d : d), 0.2 * j, 0.1 * k);
    });
  }
  p.material = {1.0e7, 0.30, 0.0};
  std::map<std::string, mesh::BoundarySet> faces = mesh::block_faces(p.mesh);
  p.sets["clamped"] = faces.at("s1=0");
  p.sets["tip"] = faces.at("s1=1");
  p.dirichlet.push_back({"clamped", {true, true, true}, Eigen::Vector3d::Zero(), {}});
  const Eigen::Vector3d unit[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                   Eigen::Vector3d::UnitZ()};
  if (l != MhLoad::twist) {
    const Eigen::Vector3d F = unit[static_cast<int>(l)];
    p.tractions.push_back({"tip", mesh::traction_for_resultant(p, "tip", F), {}});
    return p;
  }
  // Unit moment about x (macneal_harder_problem's comment). The consistent nodal forces of a
  // linear traction are exactly int N_a t dA, so their moments are exact: alpha, beta and c
  // come from the nodal forces of trial fields.
  const std::vector<int>& tip = p.sets["tip"].nodes;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int n : tip) centre += p.mesh.nodes.row(n).transpose();
  centre /= static_cast<double>(tip.size());
  const auto moment_of = [&](const mesh::Field& field) {
    mesh::Problem q = p;
    mesh::SurfaceTraction t;
    t.set = "tip";
    t.field = field;
    q.tractions = {t};
    const Eigen::MatrixX3d f = mesh::consistent_nodal_loads(q);
    Eigen::Vector3d M = Eigen::Vector3d::Zero();
    for (int n : tip) M += (p.mesh.nodes.row(n).transpose() - centre).cross(f.row(n).transpose());
    return M;
  };
  // Moments of the unit fields t = (0, 0, y'), (0, 0, x'), (0, -z', 0), (0, x', 0):
  const auto off = [centre](const Eigen::Vector3d& x) { return (x - centre).eval(); };
  const Eigen::Vector3d My =
      moment_of([&](const Eigen::Vector3d& x) { return Eigen::Vector3d(0, 0, off(x)(1)); });
  const Eigen::Vector3d Mx =
      moment_of([&](const Eigen::Vector3d& x) { return Eigen::Vector3d(0, 0, off(x)(0)); });
  const Eigen::Vector3d Mz =
      moment_of([&](const Eigen::Vector3d& x) { return Eigen::Vector3d(0, -off(x)(2), 0); });
  const Eigen::Vector3d Mxy =
      moment_of([&](const Eigen::Vector3d& x) { return Eigen::Vector3d(0, off(x)(0), 0); });
  // t_z = y' - alpha x': moment about y zero; t_y = -(z' - beta x'): moment about z zero.
  const double alpha = std::abs(Mx(1)) > 1e-14 * std::abs(My(0)) ? My(1) / Mx(1) : 0.0;
  const double beta = std::abs(Mxy(2)) > 1e-14 * std::abs(My(0)) ? -Mz(2) / Mxy(2) : 0.0;
  const double M = (My - alpha * Mx + Mz + beta * Mxy)(0);
  const double c = 1.0 / M;
  mesh::SurfaceTraction t;
  t.set = "tip";
  t.field = [centre, alpha, beta, c](const Eigen::Vector3d& x) {
    const Eigen::Vector3d d = x - centre;
    return Eigen::Vector3d(0, -c * (d(2) - beta * d(0)), c * (d(1) - alpha * d(0)));
  };
  p.tractions.push_back(t);
  return p;
}

double mh_tip_value(const mesh::Problem& p, MhLoad l, const Eigen::MatrixX3d& u) {
  const std::vector<int>& tip = p.set("tip").nodes;
  if (l != MhLoad::twist) {
    double s = 0;
    for (int n : tip) s += u(n, static_cast<int>(l));
    return s / static_cast<double>(tip.size());
  }
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (int n : tip) centre += p.mesh.nodes.row(n).transpose();
  centre /= static_cast<double>(tip.size());
  double num = 0, den = 0;
  for (int n : tip) {
    const double y = p.mesh.nodes(n, 1) - centre(1), z = p.mesh.nodes(n, 2) - centre(2);
    num += y * u(n, 2) - z * u(n, 1);
    den += y * y + z * z;
  }
  return num / den;
}

// ---- Cook's membrane -------------------------------------------------------------------------

mesh::Problem cook_problem(int n) {
  mesh::Problem p;
  mesh::BlockCorners X;
  X << 0, 0, 0, 48, 44, 0, 0, 44, 0, 48, 60, 0, 0, 0, 1, 48, 44, 1, 0, 44, 1, 48, 60, 1;
  p.mesh = mesh::mapped_block(X, {n, n, 1});
  p.material = {1.0, 1.0 / 3.0, 0.0};
  std::map<std::string, mesh::BoundarySet> faces = mesh::block_faces(p.mesh);
  p.sets["clamped"] = faces.at("s1=0");
  p.sets["loaded"] = faces.at("s1=1");
  p.dirichlet.push_back({"clamped", {true, true, true}, Eigen::Vector3d::Zero(), {}});
  p.tractions.push_back(
      {"loaded", mesh::traction_for_resultant(p, "loaded", Eigen::Vector3d(0, 1, 0)), {}});
  return p;
}

mesh::Problem cook_finite_strain_problem(int n) {
  mesh::Problem p;
  mesh::BlockCorners X;
  X << 0, 0, 0, 48, 44, 0, 0, 44, 0, 48, 60, 0, 0, 0, 1, 48, 44, 1, 0, 44, 1, 48, 60, 1;
  p.mesh = mesh::mapped_block(X * 1e-3, {n, n, 1});
  const double mu = 422.5e3, nu = 0.3;
  p.material = {2 * mu * (1 + nu), nu, 0.0};
  std::map<std::string, mesh::BoundarySet> faces = mesh::block_faces(p.mesh);
  p.sets["clamped"] = faces.at("s1=0");
  p.sets["loaded"] = faces.at("s1=1");
  p.sets["z0"] = faces.at("s3=0");
  p.sets["z1"] = faces.at("s3=1");
  p.dirichlet.push_back({"clamped", {true, true, true}, Eigen::Vector3d::Zero(), {}});
  p.dirichlet.push_back({"z0", {false, false, true}, Eigen::Vector3d::Zero(), {}});
  p.dirichlet.push_back({"z1", {false, false, true}, Eigen::Vector3d::Zero(), {}});
  p.tractions.push_back({"loaded", Eigen::Vector3d(0, 1.0 / (16e-3 * 1e-3), 0), {}});
  return p;
}

double cook_corner_value(const mesh::Problem& p, const Eigen::MatrixX3d& u) {
  double s = 0;
  int count = 0;
  for (int n = 0; n < p.mesh.num_nodes(); ++n)
    if (std::abs(p.mesh.nodes(n, 0) - 48) < 1e-9 && std::abs(p.mesh.nodes(n, 1) - 60) < 1e-9) {
      s += u(n, 1);
      ++count;
    }
  if (count == 0) throw InputError("Cook's membrane: no node at (48, 60)");
  return s / count;
}

}  // namespace mssfem::experiments
