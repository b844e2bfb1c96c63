// The element-local brick finite elements (models/brick_fem.hpp): element matrices, patch
// tests, pure bending, locking, and the LinearBrickModel as a ForceModel.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "../mss/mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::models {
namespace {

using mss::SparseMatrix;
constexpr BrickFormulation kAll[] = {BrickFormulation::q1, BrickFormulation::q1i,
                                     BrickFormulation::q1_bbar};

const char* name(BrickFormulation f) {
  switch (f) {
    case BrickFormulation::q1:
      return "q1";
    case BrickFormulation::q1i:
      return "q1i";
    case BrickFormulation::q1_bbar:
      return "q1_bbar";
  }
  return "?";
}

/// A non-parallelepiped brick: box 1 x 1.3 x 0.8 with every corner moved by up to 0.15.
BrickNodes distorted_brick() {
  BrickNodes X;
  for (int a = 0; a < 8; ++a) {
    const Eigen::Vector3d s((a & 1) ? 1 : 0, (a & 2) ? 1 : 0, (a & 4) ? 1 : 0);
    const Eigen::Vector3d p(std::sin(1.7 * a + 0.3), std::cos(2.3 * a), std::sin(0.9 * a + 1.1));
    X.row(a) = (s.cwiseProduct(Eigen::Vector3d(1.0, 1.3, 0.8)) + 0.15 * p).transpose();
  }
  return X;
}

/// Solves K u = f with u prescribed on `fixed` (dof -> value): sparse LDL^T of the free block.
Eigen::VectorXd solve_fixed(const SparseMatrix& K, const Eigen::VectorXd& f,
                            const std::map<int, double>& fixed) {
  const int n = static_cast<int>(K.rows());
  Eigen::VectorXd u = Eigen::VectorXd::Zero(n);
  std::vector<int> free_index(static_cast<size_t>(n), -1);
  for (const auto& [d, v] : fixed) u(d) = v;
  int nf = 0;
  for (int i = 0; i < n; ++i)
    if (!fixed.count(i)) free_index[static_cast<size_t>(i)] = nf++;
  Eigen::VectorXd rhs(nf);
  for (int i = 0; i < n; ++i)
    if (free_index[static_cast<size_t>(i)] >= 0) rhs(free_index[static_cast<size_t>(i)]) = f(i);
  std::vector<Eigen::Triplet<double>> t;
  for (int c = 0; c < n; ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
      const int r = static_cast<int>(it.row());
      const int fr = free_index[static_cast<size_t>(r)], fc = free_index[static_cast<size_t>(c)];
      if (fr < 0) continue;
      if (fc >= 0)
        t.emplace_back(fr, fc, it.value());
      else
        rhs(fr) -= it.value() * u(c);
    }
  SparseMatrix Kff(nf, nf);
  Kff.setFromTriplets(t.begin(), t.end());
  Eigen::SimplicialLDLT<SparseMatrix> ldlt(Kff);
  EXPECT_EQ(ldlt.info(), Eigen::Success);
  const Eigen::VectorXd uf = ldlt.solve(rhs);
  for (int i = 0; i < n; ++i)
    if (free_index[static_cast<size_t>(i)] >= 0) u(i) = uf(free_index[static_cast<size_t>(i)]);
  return u;
}

// ---------------------------------------------------------------------------------------------
// Element matrix

// A distorted brick's matrix is symmetric, annihilates the 6 rigid-body modes, and is positive
// definite on the other 18: exactly 6 zero eigenvalues. Round-off in the 24x24 products and (q1i)
// the condensation is ~1e-16 relative; 1e-12 / 1e-10 leave margin. Measured: asymmetry
// ~1e-16 relative; rigid eigenvalues < 1e-16 of the largest; smallest nonzero / largest =
// 0.0198 (q1), 0.0187 (q1i), 0.0198 (q1_bbar), so 1e-3 is a 20x margin.
TEST(BrickStiffness, SymmetricWithExactlySixRigidModes) {
  const BrickNodes X = distorted_brick();
  for (BrickFormulation f : kAll) {
    SCOPED_TRACE(name(f));
    const BrickMatrix K = brick_stiffness(X, 1000.0, 0.3, f);
    EXPECT_LE((K - K.transpose()).norm(), 1e-12 * K.norm());
    // Rigid modes: translations e_r and rotations w x X_a give K r = 0.
    for (int m = 0; m < 6; ++m) {
      Eigen::Matrix<double, 24, 1> r;
      for (int a = 0; a < 8; ++a) {
        const Eigen::Vector3d e = Eigen::Vector3d::Unit(m % 3);
        r.segment<3>(3 * a) = m < 3 ? e : Eigen::Vector3d(e.cross(X.row(a).transpose()));
      }
      EXPECT_LE((K * r).norm(), 1e-12 * K.norm() * r.norm()) << "rigid mode " << m;
    }
    const Eigen::SelfAdjointEigenSolver<BrickMatrix> es(0.5 * (K + K.transpose()));
    const auto& ev = es.eigenvalues();  // ascending
    const double lmax = ev(23);
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(ev(i)), 1e-10 * lmax) << "eigenvalue " << i;
    EXPECT_GT(ev(6), 1e-3 * lmax);
  }
}

// ---------------------------------------------------------------------------------------------
// Patch test (Irons; Taylor, Beresford & Wilson 1976 for incompatible modes)

/// 2x2x2 patch, node i + 3 j + 9 k at (xs[i], ys[j], zs[k]); node 13 is the interior one.
Eigen::MatrixX3d patch_nodes(const double xs[3], const double ys[3], const double zs[3]) {
  Eigen::MatrixX3d P(27, 3);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 3; ++i) P.row(i + 3 * j + 9 * k) << xs[i], ys[j], zs[k];
  return P;
}

/// Worst relative error of the interior node over the six unit strain states.
double patch_error(const Eigen::MatrixX3d& P, BrickFormulation f, double nu) {
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(81, 81);
  for (int bk = 0; bk < 2; ++bk)
    for (int bj = 0; bj < 2; ++bj)
      for (int bi = 0; bi < 2; ++bi) {
        int node[8];
        BrickNodes X;
        for (int a = 0; a < 8; ++a) {
          node[a] = (bi + (a & 1)) + 3 * (bj + ((a >> 1) & 1)) + 9 * (bk + ((a >> 2) & 1));
          X.row(a) = P.row(node[a]);
        }
        const BrickMatrix Ke = brick_stiffness(X, 1000.0, nu, f);
        for (int a = 0; a < 8; ++a)
          for (int b = 0; b < 8; ++b)
            K.block<3, 3>(3 * node[a], 3 * node[b]) += Ke.block<3, 3>(3 * a, 3 * b);
      }
  double worst = 0;
  for (int s = 0; s < 6; ++s) {
    // Strain state s: eps_ii = 1 (s < 3), or engineering shear gamma = 1 on the pair s - 3.
    Eigen::Matrix3d eps = Eigen::Matrix3d::Zero();
    if (s < 3) {
      eps(s, s) = 1;
    } else {
      const int i = s - 3, j = (s - 2) % 3;  // xy, yz, zx
      eps(i, j) = eps(j, i) = 0.5;
    }
    Eigen::VectorXd u(81);
    for (int n = 0; n < 27; ++n) u.segment<3>(3 * n) = eps * P.row(n).transpose();
    const Eigen::Vector3d exact = u.segment<3>(39);
    // Interior node from K_ii u_i = -sum_b K_ib u_b (boundary displacements prescribed).
    u.segment<3>(39).setZero();
    const Eigen::Vector3d rhs = -(K.middleRows<3>(39) * u);
    const Eigen::Vector3d ui = K.block<3, 3>(39, 39).ldlt().solve(rhs);
    worst = std::max(worst, (ui - exact).norm() / P.rowwise().norm().maxCoeff());
  }
  return worst;
}

// Every formulation reproduces a homogeneous strain exactly (consistency), on a patch of unequal
// boxes and on a distorted patch; q1i only thanks to Taylor's correction. Measured with scratch
// variants of q1i on the distorted patch (relative error of the interior node, nu = 0.3 / 0.49):
// Wilson's original bubbles (J at the Gauss point, no weight) 2.3e-2 / 0.15; J0 without the
// det J0 / det J weight 5.3e-3 / 3.8e-2; Taylor's form (J0 and the weight) 2.1e-16. Exact
// arithmetic gives 0; measured <= 2.6e-16 for every case here, so 1e-10 is round-off margin.
TEST(BrickStiffness, PatchTestExactOnBoxAndDistortedPatch) {
  const double xs[3] = {0, 0.7, 2.0}, ys[3] = {0, 1.3, 2.1}, zs[3] = {0, 0.4, 1.5};
  const Eigen::MatrixX3d box = patch_nodes(xs, ys, zs);
  Eigen::MatrixX3d distorted = box;
  for (int n = 0; n < 27; ++n)
    distorted.row(n) +=
        0.08 * Eigen::RowVector3d(std::sin(2.1 * n + 0.4), std::cos(1.3 * n), std::sin(0.7 * n));
  distorted.row(13) += Eigen::RowVector3d(0.15, -0.12, 0.1);  // interior node off-centre
  for (BrickFormulation f : kAll)
    for (double nu : {0.3, 0.49}) {
      SCOPED_TRACE(std::string(name(f)) + " nu " + std::to_string(nu));
      EXPECT_LT(patch_error(box, f, nu), 1e-10);
      EXPECT_LT(patch_error(distorted, f, nu), 1e-10);
    }
}

// ---------------------------------------------------------------------------------------------
// Pure bending of a one-layer cantilever (4 x 1 x 1 unit cubes, E = 1000 Pa)

struct Beam {
  mesh::HexMesh mesh = mss::testing::block(4, 1, 1, Eigen::Vector3d::Ones());
  double L = 4, E = 1000, M = 1, I = 1.0 / 12, yc = 0.5, zc = 0.5;  // section 1 x 1
  double kappa() const { return M / (E * I); }
};

/// Consistent nodal forces int N_a sigma_xx dA of sigma_xx = M (z - zc) / I on the x = L face
/// (2 x 2 Gauss on each face: exact for the bilinear times linear integrand).
Eigen::VectorXd end_moment_loads(const Beam& b) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * b.mesh.num_nodes());
  for (int e = 0; e < b.mesh.num_bricks(); ++e) {
    if (std::abs(b.mesh.nodes(b.mesh.bricks(e, 1), 0) - b.L) > 1e-12) continue;
    const Eigen::Vector3d lo = b.mesh.nodes.row(b.mesh.bricks(e, 0)).transpose();
    const double hy = b.mesh.sizes(e, 1), hz = b.mesh.sizes(e, 2);
    for (int g = 0; g < 4; ++g) {
      const double eta = ((g & 1) ? 1 : -1) / std::sqrt(3.0),
                   zeta = ((g & 2) ? 1 : -1) / std::sqrt(3.0);
      const double z = lo.z() + hz * (1 + zeta) / 2, w = hy * hz / 4;
      const double sigma = b.M * (z - b.zc) / b.I;
      for (int a : {1, 3, 5, 7}) {
        const double Ny = (a & 2) ? (1 + eta) / 2 : (1 - eta) / 2;
        const double Nz = (a & 4) ? (1 + zeta) / 2 : (1 - zeta) / 2;
        f(3 * b.mesh.bricks(e, a)) += Ny * Nz * sigma * w;
      }
    }
  }
  return f;
}

/// Saint-Venant pure bending about y (kappa = M / EI), y and z from the section's centroid.
Eigen::Vector3d bending_field(const Beam& b, double nu, const Eigen::Vector3d& p) {
  const double k = b.kappa(), x = p.x(), y = p.y() - b.yc, z = p.z() - b.zc;
  return {k * x * z, -nu * k * y * z, -k * x * x / 2 - nu * k * (z * z - y * y) / 2};
}

/// Displacements (#N x 3) under the end moment, the x = 0 nodes held at the exact field.
Eigen::MatrixX3d bend(const Beam& b, double nu, BrickFormulation f) {
  const LinearBrickModel model(b.mesh, mesh::Material{b.E, nu, 0.0}, f);
  std::map<int, double> fixed;
  for (int n = 0; n < b.mesh.num_nodes(); ++n)
    if (std::abs(b.mesh.nodes(n, 0)) < 1e-12) {
      const Eigen::Vector3d u = bending_field(b, nu, b.mesh.nodes.row(n).transpose());
      for (int r = 0; r < 3; ++r) fixed[3 * n + r] = u(r);
    }
  return mss::unflatten(solve_fixed(model.stiffness(), end_moment_loads(b), fixed));
}

// q1i contains the bending field (the x^2, y^2, z^2 parts are its bubbles), so it is exact for a
// pure moment: the tip deflection equals Euler-Bernoulli M L^2 / (2 E I) at nu = 0 (x = 0
// clamped, which is the exact field there), and every node matches the Saint-Venant field at
// nu = 0.3. Round-off only (cond(K) ~ 1e4); measured error 4.8e-14 of the tip deflection.
TEST(BrickStiffness, IncompatibleModesBendExactly) {
  const Beam b;
  const double tip = b.M * b.L * b.L / (2 * b.E * b.I);  // 0.096 m
  for (double nu : {0.0, 0.3}) {
    SCOPED_TRACE(nu);
    const Eigen::MatrixX3d u = bend(b, nu, BrickFormulation::q1i);
    double err = 0;
    for (int n = 0; n < b.mesh.num_nodes(); ++n) {
      const Eigen::Vector3d p = b.mesh.nodes.row(n).transpose();
      err = std::max(err, (u.row(n).transpose() - bending_field(b, nu, p)).cwiseAbs().maxCoeff());
      if (nu == 0.0 && std::abs(p.x() - b.L) < 1e-12) {
        EXPECT_NEAR(-u(n, 2), tip, 1e-10 * tip) << "tip node " << n;
      }
    }
    EXPECT_LT(err, 1e-10 * tip);
  }
}

// Plain q1 cannot represent u_z ~ x^2 inside a brick: the linear interpolant leaves a parasitic
// shear gamma_xz = kappa (x - x_mid), and the bending stiffness grows by 1 + (G/E)(h_x/h_z)^2 =
// 1.5 for cubes at nu = 0 (G = E/2). The Q1 minimiser is exactly that mode (u_x = kappa_h x z,
// u_z = Q1 interpolant of -kappa_h x^2/2), so the tip deflection ratio is 2/3; measured
// 0.666666666667. The tolerance is round-off.
TEST(BrickStiffness, TrilinearBrickLocksInBending) {
  const Beam b;
  const Eigen::MatrixX3d u = bend(b, 0.0, BrickFormulation::q1);
  const double tip = b.M * b.L * b.L / (2 * b.E * b.I);
  for (int n = 0; n < b.mesh.num_nodes(); ++n)
    if (std::abs(b.mesh.nodes(n, 0) - b.L) < 1e-12) {
      EXPECT_NEAR(-u(n, 2) / tip, 2.0 / 3.0, 1e-10) << "tip node " << n;
    }
}

// ---------------------------------------------------------------------------------------------
// Volumetric locking at nu = 0.4999

/// Mean tip deflection of the tip-loaded 8 x 2 x 2 cantilever (bricks 0.5 m, 4 x 1 x 1 m).
double tip_deflection(double nu, BrickFormulation f) {
  mesh::Problem p;
  p.mesh = mss::testing::block(8, 2, 2, Eigen::Vector3d::Constant(0.5));
  p.material = mesh::Material{1000.0, nu, 0.0};
  p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
  p.sets["tip"] = mesh::faces_on_plane(p.mesh, 0, 4.0);
  p.dirichlet.push_back(mesh::Dirichlet{"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
  p.tractions.push_back(mesh::SurfaceTraction{"tip", Eigen::Vector3d(0, 0, -1.0)});
  const LinearBrickModel model(p.mesh, p.material, f);
  const Eigen::VectorXd u = solve_fixed(
      model.stiffness(), mss::flatten(mesh::consistent_nodal_loads(p)), mesh::dirichlet_dofs(p));
  double s = 0;
  for (int n : p.sets.at("tip").nodes) s -= u(3 * n + 2);
  return s / static_cast<double>(p.sets.at("tip").nodes.size());
}

// A clamped cantilever's deflection is governed by E (bending) and barely by nu: Timoshenko
// beam theory gives delta(0.4999) / delta(0.3) = 1.007 (shear modulus E / 2(1 + nu)); in 3D the
// clamp's lateral constraint, stiffer when nearly incompressible, takes a few % off: the
// converged ratio is ~0.967 (q1_bbar 0.9625 on 16x4x4, 0.9672 on 24x6x6; q1i 0.929 on 24x6x6
// and rising). q1 at nu = 0.4999 locks (lambda / mu = 5000; div u ~ 0 enforced at all 8 Gauss
// points), q1_bbar's one mean-dilatation constraint per brick does not. Measured on 8x2x2:
//   delta(0.3)    = 0.2281 (q1), 0.2573 (q1_bbar) m
//   delta(0.4999) = 0.02634 (q1), 0.2432 (q1_bbar) m
//   ratio         = 0.1155 (q1), 0.9452 (q1_bbar)   (q1i: 0.762, partly locked on this mesh)
// q1's ratio stays 0.10 - 0.28 from 4x1x1 to 24x6x6; the bounds (q1 < 0.2, q1_bbar within
// [0.9, 1.0]: 3% of the converged 0.967 either way at most) leave margin on both sides.
TEST(BrickStiffness, MeanDilatationAvoidsVolumetricLocking) {
  const double q1_03 = tip_deflection(0.3, BrickFormulation::q1);
  const double q1_05 = tip_deflection(0.4999, BrickFormulation::q1);
  const double bb_03 = tip_deflection(0.3, BrickFormulation::q1_bbar);
  const double bb_05 = tip_deflection(0.4999, BrickFormulation::q1_bbar);
  EXPECT_LT(q1_05 / q1_03, 0.2);
  EXPECT_GT(bb_05 / bb_03, 0.9);
  EXPECT_LT(bb_05 / bb_03, 1.0);
  EXPECT_LT(q1_05, 0.15 * bb_05);  // measured 0.108
}

// ---------------------------------------------------------------------------------------------
// LinearBrickModel

/// 2 x 2 x 1 bricks of 1 x 1 x 0.5 m with every node moved (distorted but valid).
mesh::HexMesh distorted_block() {
  mesh::HexMesh m = mss::testing::block(2, 2, 1, Eigen::Vector3d(1, 1, 0.5));
  for (int n = 0; n < m.num_nodes(); ++n)
    m.nodes.row(n) +=
        0.1 * Eigen::RowVector3d(std::sin(1.9 * n + 0.2), std::cos(0.8 * n), std::sin(1.4 * n));
  return m;
}

// K is the sum of the element matrices (symmetrized) at their nodes; bricks of one shape share
// one element matrix (a lattice: one evaluation), distinct shapes get their own.
TEST(LinearBrickModel, AssemblesTheElementMatrices) {
  const mesh::Material mat{1000.0, 0.3, 2.0};
  const mesh::HexMesh m = distorted_block();
  for (BrickFormulation f : kAll) {
    SCOPED_TRACE(name(f));
    const LinearBrickModel model(m, mat, f);
    EXPECT_EQ(model.element_evaluations(), m.num_bricks());
    Eigen::MatrixXd K = Eigen::MatrixXd::Zero(3 * m.num_nodes(), 3 * m.num_nodes());
    for (int b = 0; b < m.num_bricks(); ++b) {
      BrickNodes X;
      for (int a = 0; a < 8; ++a) X.row(a) = m.nodes.row(m.bricks(b, a));
      const BrickMatrix Ke = brick_stiffness(X, mat.E, mat.nu, f);
      for (int a = 0; a < 8; ++a)
        for (int c = 0; c < 8; ++c)
          K.block<3, 3>(3 * m.bricks(b, a), 3 * m.bricks(b, c)) += Ke.block<3, 3>(3 * a, 3 * c);
    }
    const Eigen::MatrixXd Km = Eigen::MatrixXd(model.stiffness());
    EXPECT_LE((Km - K).cwiseAbs().maxCoeff(), 1e-12 * K.cwiseAbs().maxCoeff());
    EXPECT_EQ((Km - Km.transpose()).cwiseAbs().maxCoeff(), 0.0);  // symmetrized element matrices
    EXPECT_NEAR(model.masses().sum(), mat.rho * 2 * 2 * 0.5, 1e-12);  // rho V0 / 8 per corner
  }
  const mesh::HexMesh lattice = mss::testing::block(4, 3, 2, Eigen::Vector3d(0.5, 0.7, 0.3));
  EXPECT_EQ(LinearBrickModel(lattice, mat, BrickFormulation::q1i).element_evaluations(), 1);
}

// forces = -dW/dx, tangent = -dforces/dx, by central differences. W is quadratic, so the
// differences have no truncation error: only round-off eps |W| / h ~ 1e-16 * 1 / 1e-6 = 1e-10,
// against forces ~ 13 N (W ~ 0.5 J); 1e-7 relative is a safe bound. Measured: 9e-11 (forces),
// 4e-11 (tangent, relative to max |K_ij| ~ 1.5e3 N/m) for every formulation.
TEST(LinearBrickModel, ForcesEnergyAndTangentAgreeByFiniteDifferences) {
  const mesh::HexMesh m = distorted_block();
  for (BrickFormulation fo : kAll) {
    SCOPED_TRACE(name(fo));
    const LinearBrickModel model(m, mesh::Material{1000.0, 0.3, 1.0}, fo);
    Eigen::VectorXd x = model.rest_positions();
    for (Eigen::Index i = 0; i < x.size(); ++i)
      x(i) += 0.01 * std::sin(3.7 * static_cast<double>(i) + 1);
    const Eigen::VectorXd f = model.forces(x);
    const SparseMatrix K = model.tangent(x);
    const double h = 1e-6, fscale = f.cwiseAbs().maxCoeff();
    const double kscale = Eigen::MatrixXd(K).cwiseAbs().maxCoeff();
    double ferr = 0, kerr = 0;
    for (Eigen::Index j = 0; j < x.size(); ++j) {
      Eigen::VectorXd xp = x, xm = x;
      xp(j) += h;
      xm(j) -= h;
      ferr = std::max(ferr, std::abs(f(j) + (model.energy(xp) - model.energy(xm)) / (2 * h)));
      const Eigen::VectorXd col = -(model.forces(xp) - model.forces(xm)) / (2 * h);
      kerr = std::max(kerr, (Eigen::VectorXd(K.col(j)) - col).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(ferr, 1e-7 * fscale);
    EXPECT_LT(kerr, 1e-7 * kscale);
    EXPECT_EQ((model.energy_gradient(x) + f).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(Eigen::MatrixXd(model.energy_hessian(x) - K).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_TRUE(model.symmetric_tangent());
    EXPECT_EQ(model.forces(model.rest_positions()).cwiseAbs().maxCoeff(), 0.0);
  }
}

// The Newton solver on the linear model is one exact linear solve: its displacements equal the
// direct sparse solve of K u = f to round-off (cond(K) ~ 1e4, rtol 1e-10 on the residual): one
// Newton iteration. Measured differences 1.7e-14 - 3.6e-14 relative.
TEST(LinearBrickModel, StaticSolveEqualsDirectSolve) {
  const mesh::Problem p = mss::testing::cantilever(4, 1, 1, 1.0);
  for (BrickFormulation f : kAll) {
    SCOPED_TRACE(name(f));
    auto model = make_brick_fem_model(p.mesh, p.material, f);
    const Eigen::VectorXd fext = mss::flatten(mesh::consistent_nodal_loads(p));
    const auto dir = mesh::dirichlet_dofs(p);
    const mss::StaticResult r = mss::solve_static(*model, fext, dir);
    const Eigen::VectorXd u =
        solve_fixed(static_cast<const LinearBrickModel&>(*model).stiffness(), fext, dir);
    const Eigen::VectorXd us = mss::flatten(r.displacements);
    EXPECT_LE((us - u).cwiseAbs().maxCoeff(), 1e-9 * u.cwiseAbs().maxCoeff());
    EXPECT_EQ(r.iterations.at(0), 1);
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input

TEST(LinearBrickModel, RejectsInvertedBricksAndBadMaterial) {
  mesh::HexMesh m = mss::testing::block(3, 1, 1, Eigen::Vector3d::Ones());
  std::swap(m.bricks(1, 0), m.bricks(1, 1));
  try {
    LinearBrickModel model(m, mesh::Material{1000.0, 0.3, 1.0}, BrickFormulation::q1);
    FAIL() << "inverted brick accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 1:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("det J"), std::string::npos) << e.what();
  }
  const mesh::HexMesh ok = mss::testing::block(1, 1, 1, Eigen::Vector3d::Ones());
  EXPECT_THROW(
      make_brick_fem_model(ok, mesh::Material{1000.0, 0.5, 1.0}, BrickFormulation::q1_bbar),
      InputError);
  EXPECT_THROW(make_brick_fem_model(ok, mesh::Material{0.0, 0.3, 1.0}, BrickFormulation::q1),
               InputError);
  const BrickNodes X = distorted_brick();
  for (BrickFormulation f : kAll) {
    EXPECT_THROW(brick_stiffness(X, 1000.0, 0.5, f), InputError);
    EXPECT_THROW(brick_stiffness(X, 1000.0, -1.0, f), InputError);
    EXPECT_THROW(brick_stiffness(X, -1.0, 0.3, f), InputError);
    BrickNodes flat = X;
    flat.col(2).setZero();  // zero volume
    EXPECT_THROW(brick_stiffness(flat, 1000.0, 0.3, f), InputError);
  }
}

}  // namespace
}  // namespace mssfem::models
