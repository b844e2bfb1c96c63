// The springs-volume brick (docs/models_springs_volume.md): closed-form stiffnesses, exact
// small-strain isotropy, the volume energy's derivatives (the trilinear volume itself:
// tests/mesh/test_trilinear.cpp), the sqrt(3) aspect limit, uniaxial stress of a block, energy
// conservation of velocity Verlet, determinism.
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>
#include <string>

#include "mss_test_util.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/springs_volume.hpp"

namespace mssfem::mss {
namespace {

using testing::block;
using Voigt = Eigen::Matrix<double, 6, 6>;

const double kNus[] = {-0.5, 0.0, 0.25, 0.45};

double mu_of(double E, double nu) {
  return E / (2 * (1 + nu));
}
double lambda_of(double E, double nu) {
  return E * nu / ((1 + nu) * (1 - 2 * nu));
}

Voigt isotropic_C(double E, double nu) {
  const double l = lambda_of(E, nu), m = mu_of(E, nu);
  Voigt C = Voigt::Zero();
  C.topLeftCorner<3, 3>().setConstant(l);
  C.topLeftCorner<3, 3>().diagonal().array() += 2 * m;
  C.bottomRightCorner<3, 3>().diagonal().setConstant(m);
  return C;
}

/// Strain tensor of Voigt state A (0..2 unit normal strains, 3..5 unit engineering shears
/// gamma_yz, gamma_xz, gamma_xy), so that eps:C:eps = e_A^T C_voigt e_A.
Eigen::Matrix3d voigt_strain(int A) {
  Eigen::Matrix3d e = Eigen::Matrix3d::Zero();
  if (A < 3) {
    e(A, A) = 1;
  } else {
    const int i = (A - 2) % 3, j = (A - 1) % 3;  // 3: (1,2), 4: (2,0), 5: (0,1)
    e(i, j) = e(j, i) = 0.5;
  }
  return e;
}

/// C of one brick from its stiffnesses alone, independent of the model code:
/// C_ijkl = sum_s k_s l_s^2 n_i n_j n_k n_l / V0 over its 28 springs, plus kappa_v on C_iijj.
Voigt brick_C_from_stiffness(const Eigen::Vector3d& L, const VolumeBrickStiffness& s) {
  const int vi[6][2] = {{0, 0}, {1, 1}, {2, 2}, {1, 2}, {2, 0}, {0, 1}};
  Voigt C = Voigt::Zero();
  const auto add = [&](double k, const Eigen::Vector3d& d) {  // d = l n
    for (int A = 0; A < 6; ++A)
      for (int B = 0; B < 6; ++B)
        C(A, B) += k * d(vi[A][0]) * d(vi[A][1]) * d(vi[B][0]) * d(vi[B][1]) / d.squaredNorm();
  };
  for (int i = 0; i < 3; ++i) add(4 * s.k_edge(i), L(i) * Eigen::Vector3d::Unit(i));
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(i) = L(i);
    d(j) = L(j);
    add(2 * s.k_face(k), d);
    d(j) = -L(j);
    add(2 * s.k_face(k), d);
  }
  for (int c = 0; c < 4; ++c)
    add(s.k_body, Eigen::Vector3d((c & 1) ? -L(0) : L(0), (c & 2) ? -L(1) : L(1), L(2)));
  C /= L.prod();
  C.topLeftCorner<3, 3>().array() += s.kappa_v;
  return C;
}

/// C of a one-brick model from its rest tangent: C_AB = u_A^T K u_B / V0 with u_A = eps_A X
/// (1/2 u^T K u = V0/2 eps:C:eps).
Voigt brick_C_from_tangent(const Eigen::Vector3d& L, double E, double nu, double f) {
  const auto m = block(1, 1, 1, L);
  SpringsVolumeModel model(m, mesh::Material{E, nu, 0.0}, f);
  const Eigen::MatrixXd K = Eigen::MatrixXd(model.tangent(model.rest_positions()));
  Eigen::Matrix<double, 24, 6> U;
  for (int A = 0; A < 6; ++A) {
    const Eigen::Matrix3d e = voigt_strain(A);
    for (int n = 0; n < 8; ++n) U.col(A).segment<3>(3 * n) = e * m.nodes.row(n).transpose();
  }
  return U.transpose() * K * U / L.prod();
}

TEST(SpringsVolume, CubeClosedForm) {
  // Cube of side h: t_lo = 0, t_hi = 1/h^4. tau = 0 (f = 0): edges mu h / 4, face diagonals
  // mu h / 2, no body diagonal. Default f = 1/4 (tau = mu / (4 h^4)): edges 5 mu h / 16, faces
  // 3 mu h / 8, body 3 mu h / 16. kappa_v = lambda - mu. A handful of flops: 1e-14 relative.
  const double E = 1000, nu = 0.3, h = 0.5, mu = mu_of(E, nu), tol = 1e-14 * mu * h;
  const Eigen::Vector3d L = Eigen::Vector3d::Constant(h);
  const VolumeBrickStiffness s0 = springs_volume_stiffness(L, E, nu, 0.0);
  const VolumeBrickStiffness s = springs_volume_stiffness(L, E, nu);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(s0.k_edge(i), mu * h / 4, tol);
    EXPECT_NEAR(s0.k_face(i), mu * h / 2, tol);
    EXPECT_NEAR(s.k_edge(i), 5 * mu * h / 16, tol);
    EXPECT_NEAR(s.k_face(i), 3 * mu * h / 8, tol);
  }
  EXPECT_EQ(s0.k_body, 0.0);
  EXPECT_NEAR(s.k_body, 3 * mu * h / 16, tol);
  EXPECT_NEAR(s.kappa_v, lambda_of(E, nu) - mu, 1e-14 * E);
  EXPECT_THROW(springs_volume_stiffness(L, E, nu, 1.5), InputError);
}

TEST(SpringsVolume, RestTangentGivesIsotropicC) {
  // Cube and 1 x 1.2 x 0.8 box, nu = -0.5 .. 0.45 (kappa_v from -1.5 E to +2.8 E), the whole
  // admissible tau family (f = 0, 1/4, 1): all 36 Voigt entries of C from 1/2 u^T K u equal
  // lambda, mu, 0 to 1e-10 (lambda + 2 mu), the rest tangent being exact up to round-off.
  const double E = 1000;
  double worst = 0;
  for (const Eigen::Vector3d& L : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1.2, 0.8)})
    for (double f : {0.0, 0.25, 1.0})
      for (double nu : kNus) {
        const Voigt C0 = isotropic_C(E, nu);
        const double scale = C0(0, 0);
        const Voigt Ck = brick_C_from_tangent(L, E, nu, f);
        const Voigt Cs = brick_C_from_stiffness(L, springs_volume_stiffness(L, E, nu, f));
        EXPECT_LE((Ck - C0).cwiseAbs().maxCoeff(), 1e-10 * scale)
            << "L " << L.transpose() << " f " << f << " nu " << nu << "\n"
            << Ck;
        EXPECT_LE((Cs - C0).cwiseAbs().maxCoeff(), 1e-10 * scale) << "nu " << nu;
        worst = std::max(worst, (Ck - C0).cwiseAbs().maxCoeff() / scale);
      }
  std::cout << "[measured] max |C - C_iso| / (lambda + 2 mu) = " << worst << "\n";
}

TEST(SpringsVolume, RandomAdmissibleBoxesAreIsotropicWithNonNegativeSprings) {
  // 200 random boxes with L_max / L_min in [1, 2]: accepted iff the ratio is <= sqrt(3); an
  // accepted one has every stiffness >= 0 and C(springs + volume) isotropic to 1e-10.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.5, 1.0);
  const double E = 1000, nu = 0.2;
  int accepted = 0;
  for (int t = 0; t < 200; ++t) {
    Eigen::Vector3d L(U(rng), U(rng), U(rng));
    const bool ok = L.maxCoeff() <= kSpringsVolumeMaxAspect * L.minCoeff();
    if (!ok) {
      EXPECT_THROW(springs_volume_stiffness(L, E, nu), InputError) << L.transpose();
      continue;
    }
    ++accepted;
    const VolumeBrickStiffness s = springs_volume_stiffness(L, E, nu);
    EXPECT_GE(s.k_edge.minCoeff(), 0.0);
    EXPECT_GE(s.k_face.minCoeff(), 0.0);
    EXPECT_GE(s.k_body, 0.0);
    EXPECT_LE((brick_C_from_stiffness(L, s) - isotropic_C(E, nu)).cwiseAbs().maxCoeff(),
              1e-10 * isotropic_C(E, nu)(0, 0));
  }
  EXPECT_GT(accepted, 50);
  EXPECT_LT(accepted, 200);
}

TEST(SpringsVolume, AspectRatioLimitIsSqrt3) {
  const double E = 1000, nu = 0.3;
  // 1 x 1 x s: refused above sqrt(3) = 1.732 and below 1/sqrt(3) = 0.577, with a message naming
  // the limit; accepted just inside, all stiffnesses >= 0.
  for (double s : {1.75, 0.57, 2.0}) {
    try {
      springs_volume_stiffness(Eigen::Vector3d(1, 1, s), E, nu);
      ADD_FAILURE() << "1 x 1 x " << s << " accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("sqrt(3) = 1.73205"), std::string::npos) << e.what();
    }
  }
  for (const Eigen::Vector3d& L :
       {Eigen::Vector3d(1, 1, 1.73), Eigen::Vector3d(1, 1, 0.578), Eigen::Vector3d(0.6, 1, 1.03),
        Eigen::Vector3d(1, 1, std::sqrt(3.0)), Eigen::Vector3d(1, 1, 1 / std::sqrt(3.0))}) {
    const VolumeBrickStiffness st = springs_volume_stiffness(L, E, nu);
    EXPECT_GE(st.k_edge.minCoeff(), 0.0) << L.transpose();
    EXPECT_GE(st.k_face.minCoeff(), 0.0) << L.transpose();
    EXPECT_GE(st.k_body, 0.0) << L.transpose();
  }
  // At the limit 1 x 1 x sqrt(3) the binding springs vanish: z edges and the diagonals of the
  // faces normal to x and y (round-off, 1e-12 mu L).
  const double mu = mu_of(E, nu);
  const VolumeBrickStiffness lim =
      springs_volume_stiffness(Eigen::Vector3d(1, 1, std::sqrt(3.0)), E, nu);
  EXPECT_LE(lim.k_edge(2), 1e-12 * mu);
  EXPECT_LE(lim.k_face(0), 1e-12 * mu);
  EXPECT_LE(lim.k_face(1), 1e-12 * mu);
  EXPECT_GT(lim.k_face(2), 0.1 * mu);
  // A mesh names the offending brick: a 1 x 1 x 2 stack whose brick 1 is 1 x 1 x 1.9.
  mesh::HexMesh m = block(1, 1, 2, Eigen::Vector3d::Ones());
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 2) > 1.5) m.nodes(n, 2) = 2.9;
  m.sizes(1, 2) = 1.9;
  try {
    springs_volume_springs(m, E, nu);
    ADD_FAILURE() << "1 x 1 x 1.9 brick accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("brick 1 "), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("1.73205"), std::string::npos) << e.what();
  }
}

/// Eigenvalues of the rest tangent of an n x n x n block of L bricks (E = 1000, mu = E / 2.6 at
/// nu = 0.3), ascending.
Eigen::VectorXd rest_spectrum(const Eigen::Vector3d& L, double nu, int n = 1,
                              double f = kSpringsVolumeTauFraction) {
  SpringsVolumeModel model(block(n, n, n, L), mesh::Material{1000.0, nu, 0.0}, f);
  const Eigen::MatrixXd K = Eigen::MatrixXd(model.tangent(model.rest_positions()));
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(K).eigenvalues();
}
int zero_modes(const Eigen::VectorXd& ev) {  // |eig| <= 1e-9 max: round-off is ~1e-15 max
  return static_cast<int>((ev.array().abs() <= 1e-9 * ev.maxCoeff()).count());
}

TEST(SpringsVolume, RestTangentHasOnlyRigidZeroModes) {
  // Default member: strictly inside the limit the rest tangent of one brick has exactly the 6
  // rigid zero modes, for kappa_v < 0 (nu = -0.5, 0) as for kappa_v > 0; the softest other
  // mode, per mu V0^(1/3), is 0.375 (cube), 0.0070 (1 x 1 x 1.7, near the limit: it vanishes
  // there linearly). Bound 1e-3 (well above round-off, 1e-12). At the limits 1 x 1 x sqrt(3)
  // and 1 x 1 x 1/sqrt(3) the binding springs vanish: 4 and 3 extra mechanisms.
  for (double nu : kNus)
    for (const Eigen::Vector3d& L : {Eigen::Vector3d(1, 1, 1), Eigen::Vector3d(1, 1.2, 0.8),
                                     Eigen::Vector3d(1, 1, 1.7), Eigen::Vector3d(1, 1, 0.6)}) {
      const Eigen::VectorXd ev = rest_spectrum(L, nu);
      EXPECT_EQ(zero_modes(ev), 6) << L.transpose() << " nu " << nu;
      const double soft = ev(6) / (mu_of(1000, nu) * std::cbrt(L.prod()));
      EXPECT_GT(soft, 1e-3) << L.transpose() << " nu " << nu << ": " << ev.transpose();
      if (nu == 0.25)
        std::cout << "[measured] " << L.transpose()
                  << ": softest non-rigid / (mu V0^1/3) = " << soft << "\n";
    }
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, std::sqrt(3.0)), 0.3)), 10);
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, 1 / std::sqrt(3.0)), 0.3)), 9);
}

TEST(SpringsVolume, MinimalTauMemberHasMechanismsDefaultHasNone) {
  // Why not tau = t_lo (f = 0): a 1 x 1 x 0.667 brick then has zero x and y edges (an extra
  // zero mode), and a 3 x 3 x 3 block of 1 x 1 x sqrt(1.5) bricks (zero z edges and body
  // diagonals) a global mechanism. The default f = 1/4 has only the 6 rigid modes in both.
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, 0.667), 0.3, 1, 0.0)), 7);
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, 0.667), 0.3, 1)), 6);
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, std::sqrt(1.5)), 0.3, 3, 0.0)), 7);
  EXPECT_EQ(zero_modes(rest_spectrum(Eigen::Vector3d(1, 1, std::sqrt(1.5)), 0.3, 3)), 6);
}

/// The brick 1 x 1.2 x 0.8 with every corner moved by up to +-10 % of its smallest size.
BrickPositions deformed_brick(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(-0.08, 0.08);
  BrickPositions X;
  for (int a = 0; a < 8; ++a)
    X.row(a) << ((a & 1) ? 1.0 : 0.0) + U(rng), ((a & 2) ? 1.2 : 0.0) + U(rng),
        ((a & 4) ? 0.8 : 0.0) + U(rng);
  return X;
}

TEST(SpringsVolume, VolumeEnergyDerivativesMatchFiniteDifferences) {
  // Central differences, step 1e-6 m: truncation ~ step^2 |W'''| ~ 1e-12 and round-off
  // ~ 1e-16 |W| / step ~ 1e-10 relative to the gradient / Hessian scale; tolerance 1e-7.
  const double V0 = 0.96, h = 1e-6;
  for (double kappa : {-1500.0, 2800.0}) {
    const BrickPositions X = deformed_brick(11);
    const BrickVector g = volume_energy_gradient(X, V0, kappa);
    const BrickMatrix H = volume_energy_hessian(X, V0, kappa);
    EXPECT_LE((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-12 * H.cwiseAbs().maxCoeff());
    BrickVector gfd;
    BrickMatrix Hfd;
    for (int d = 0; d < 24; ++d) {
      BrickPositions Xp = X, Xm = X;
      Xp(d / 3, d % 3) += h;
      Xm(d / 3, d % 3) -= h;
      gfd(d) = (volume_energy(Xp, V0, kappa) - volume_energy(Xm, V0, kappa)) / (2 * h);
      Hfd.col(d) =
          (volume_energy_gradient(Xp, V0, kappa) - volume_energy_gradient(Xm, V0, kappa)) / (2 * h);
    }
    EXPECT_LE((g - gfd).cwiseAbs().maxCoeff(), 1e-7 * g.cwiseAbs().maxCoeff());
    EXPECT_LE((H - Hfd).cwiseAbs().maxCoeff(), 1e-7 * H.cwiseAbs().maxCoeff());
  }
}

TEST(SpringsVolume, ModelForcesAndTangentMatchFiniteDifferences) {
  // 2 x 1 x 1 block of 0.5 x 0.6 x 0.4 bricks (tau > 0), nu = 0.1 (kappa_v < 0) and 0.45, every
  // node moved by up to +-10 % of the smallest size (finite strain). forces = -dW/dx and
  // tangent = -df/dx by central differences (step 1e-7 m: errors ~1e-9 relative, see above;
  // tolerance 1e-6 of the largest entry); sum f = 0 and sum x x f = 0 (translation and
  // rotation invariance) to round-off.
  const auto m = block(2, 1, 1, Eigen::Vector3d(0.5, 0.6, 0.4));
  for (double nu : {0.1, 0.45}) {
    SpringsVolumeModel model(m, mesh::Material{1000.0, nu, 1.0});
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> U(-0.04, 0.04);
    Eigen::VectorXd x = model.rest_positions();
    for (Eigen::Index d = 0; d < x.size(); ++d) x(d) += U(rng);
    const Eigen::VectorXd f = model.forces(x);
    const Eigen::MatrixXd K = Eigen::MatrixXd(model.tangent(x));
    EXPECT_LE((f + model.energy_gradient(x)).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LE((K - K.transpose()).cwiseAbs().maxCoeff(), 1e-12 * K.cwiseAbs().maxCoeff());
    const double h = 1e-7;
    Eigen::VectorXd ffd(x.size());
    Eigen::MatrixXd Kfd(x.size(), x.size());
    for (Eigen::Index d = 0; d < x.size(); ++d) {
      Eigen::VectorXd xp = x, xm = x;
      xp(d) += h;
      xm(d) -= h;
      ffd(d) = -(model.energy(xp) - model.energy(xm)) / (2 * h);
      Kfd.col(d) = -(model.forces(xp) - model.forces(xm)) / (2 * h);
    }
    const double fmax = f.cwiseAbs().maxCoeff(), kmax = K.cwiseAbs().maxCoeff();
    EXPECT_LE((f - ffd).cwiseAbs().maxCoeff(), 1e-6 * fmax) << "nu " << nu;
    EXPECT_LE((K - Kfd).cwiseAbs().maxCoeff(), 1e-6 * kmax) << "nu " << nu;
    Eigen::Vector3d F = Eigen::Vector3d::Zero(), M = Eigen::Vector3d::Zero();
    for (int n = 0; n < m.num_nodes(); ++n) {
      F += f.segment<3>(3 * n);
      M += x.segment<3>(3 * n).cross(f.segment<3>(3 * n));
    }
    EXPECT_LE(F.norm(), 1e-12 * fmax);
    EXPECT_LE(M.norm(), 1e-12 * fmax);
    std::cout << "[measured] nu " << nu
              << ": |f - f_fd| / |f|max = " << (f - ffd).cwiseAbs().maxCoeff() / fmax
              << ", |K - K_fd| / |K|max = " << (K - Kfd).cwiseAbs().maxCoeff() / kmax << "\n";
  }
}

TEST(SpringsVolume, FactoryValidatesInputAndLumpsMasses) {
  // Bad E, nu (0.5: no finite lambda) and rho are InputErrors; a valid model is symmetric,
  // force-free at rest (J = 1 exactly, springs at rest length) and lumps rho V0 / 8 per corner:
  // total mass rho V to round-off.
  const auto m = block(2, 1, 1, Eigen::Vector3d(0.5, 0.6, 0.4));
  EXPECT_THROW(make_springs_volume_model(m, mesh::Material{1000.0, 0.5, 1.0}), InputError);
  EXPECT_THROW(make_springs_volume_model(m, mesh::Material{-1.0, 0.3, 1.0}), InputError);
  EXPECT_THROW(make_springs_volume_model(m, mesh::Material{1000.0, 0.3, -1.0}), InputError);
  const auto model = make_springs_volume_model(m, mesh::Material{1000.0, 0.3, 7.0});
  EXPECT_TRUE(model->symmetric_tangent());
  EXPECT_NEAR(model->masses().sum(), 7.0 * 2 * 0.12, 1e-12);
  EXPECT_LE(model->forces(model->rest_positions()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(model->energy(model->rest_positions()), 1e-20);
}

TEST(SpringsVolume, CollapsedBrickThrowsSolverErrorNamingIt) {
  // 1 x 1 x 2 stack; the top nodes pushed below brick 1's bottom face: J(brick 1) = -0.5.
  const auto m = block(1, 1, 2, Eigen::Vector3d::Ones());
  SpringsVolumeModel model(m, mesh::Material{1000.0, 0.3, 1.0});
  Eigen::VectorXd x = model.rest_positions();
  for (int n = 0; n < m.num_nodes(); ++n)
    if (m.nodes(n, 2) > 1.5) x(3 * n + 2) = 0.5;
  EXPECT_NEAR(model.volume_ratios(x)(1), -0.5, 1e-14);
  for (int which = 0; which < 3; ++which) {
    try {
      if (which == 0) model.forces(x);
      if (which == 1) model.tangent(x);
      if (which == 2) model.energy(x);
      ADD_FAILURE() << "no SolverError (" << which << ")";
    } catch (const SolverError& e) {
      EXPECT_NE(std::string(e.what()).find("brick 1 "), std::string::npos) << e.what();
    }
  }
}

TEST(SpringsVolume, BlockUniaxialStressGivesEAndNu) {
  // 4 x 2 x 2 block of 0.25 x 0.3 x 0.2 bricks, symmetry rollers, uniform dead normal traction
  // sigma on the far face of each axis. Small strain: the per-brick nodal forces of an affine
  // normal strain equal the consistent face loads (doc), so the linear solution is exactly
  // affine, eps_i = sigma / E, eps_j = -nu sigma / E. At finite load the geometric nonlinearity
  // adds b sigma: eps / sigma = a + b sigma + O(sigma^2). Two loads (1e-6 E, 2e-6 E) give the
  // linear compliance a = 2 eps1 / sigma1 - eps2 / sigma2 to O(sigma^2) ~ 1e-10 plus the
  // solver's rtol 1e-12: tolerance 1e-7 relative. The raw strains at 1e-6 E are within
  // 20 sigma / E (b E^2 measured <= 12, at nu = -0.5) of the linear ones.
  const auto m = block(4, 2, 2, Eigen::Vector3d(0.25, 0.3, 0.2));
  const double E = 1000, s1 = 1e-6 * E;
  StaticOptions so;
  so.rtol = 1e-12;
  double worst_lin = 0, worst_raw = 0;
  for (double nu : kNus) {
    SpringsVolumeModel model(m, mesh::Material{E, nu, 0.0});
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d eps[2];
      StaticResult r1;
      for (int k = 0; k < 2; ++k) {
        const StaticResult r = solve_static(
            model, testing::face_stress_loads(m, (k + 1) * s1 * Eigen::Vector3d::Unit(i)),
            testing::symmetry_rollers(m), so);
        eps[k] = testing::mean_strains(m, r.displacements) / ((k + 1) * s1 / E);
        if (k == 0) r1 = r;
      }
      const Eigen::Vector3d lin = 2 * eps[0] - eps[1];  // a E per axis
      Eigen::Vector3d expect = Eigen::Vector3d::Constant(-nu);
      expect(i) = 1;
      EXPECT_LE((lin - expect).cwiseAbs().maxCoeff(), 1e-7) << "nu " << nu << " axis " << i;
      EXPECT_LE((eps[0] - expect).cwiseAbs().maxCoeff(), 20 * s1 / E) << "nu " << nu;
      worst_lin = std::max(worst_lin, (lin - expect).cwiseAbs().maxCoeff());
      worst_raw = std::max(worst_raw, (eps[0] - expect).cwiseAbs().maxCoeff());
      // Every node on the affine field u = eps X (no hourglassing), to the same 20 sigma / E.
      const Eigen::Vector3d e1 = eps[0] * s1 / E;
      double dev = 0;
      for (int n = 0; n < m.num_nodes(); ++n)
        dev = std::max(
            dev, (r1.displacements.row(n).transpose() - e1.cwiseProduct(m.nodes.row(n).transpose()))
                     .cwiseAbs()
                     .maxCoeff());
      EXPECT_LE(dev, 20 * s1 / E * (s1 / E)) << "nu " << nu << " axis " << i;
    }
  }
  std::cout << "[measured] linear (extrapolated) |eps E / sigma - expected| <= " << worst_lin
            << ", raw at sigma = 1e-6 E: " << worst_raw << "\n";
}

TEST(SpringsVolume, CantileverBendingConvergesAndIsSofterThanBaudet) {
  // Clamped 8 x 1 x 1 m cantilever (E = 1000 Pa, nu = 0.3), tip shear 1e-3 N (linear regime),
  // r = 1, 2 cubes through the thickness. The brick is exact for homogeneous strain only:
  // bending is over-stiff (like trilinear FEM), and converges under refinement. Measured
  // tip deflection / Timoshenko (PL^3/3EI + PL/(5/6 G A)): 0.4949 and 0.7859 (Baudet with its
  // `deformation` corrective rule: 0.3980 and 0.6997). Pinned to 1e-3 (the numbers are
  // deterministic to rtol 1e-10; the pin guards the member choice).
  const double E = 1000, L = 8, P = 1e-3, I = 1.0 / 12, G = E / 2.6;
  const double timo = P * L * L * L / (3 * E * I) + P * L / (5.0 / 6 * G);
  const double expect[2] = {0.4949, 0.7859}, baudet[2] = {0.3980, 0.6997};
  for (int r = 1; r <= 2; ++r) {
    mesh::Problem p;
    p.mesh = block(8 * r, r, r, Eigen::Vector3d::Constant(1.0 / r));
    p.material = mesh::Material{E, 0.3, 0.0};
    p.sets["clamp"] = mesh::faces_on_plane(p.mesh, 0, 0.0);
    p.sets["tip"] = mesh::faces_on_plane(p.mesh, 0, L);
    p.dirichlet.push_back(mesh::Dirichlet{"clamp", {true, true, true}, Eigen::Vector3d::Zero()});
    p.tractions.push_back(mesh::SurfaceTraction{
        "tip", mesh::traction_for_resultant(p, "tip", Eigen::Vector3d(0, 0, -P))});
    const Eigen::VectorXd f = flatten(mesh::consistent_nodal_loads(p));
    const auto tip = [&](ForceModel& model) {
      const StaticResult res = solve_static(model, f, mesh::dirichlet_dofs(p));
      double w = 0;
      for (int n : p.set("tip").nodes) w -= res.displacements(n, 2);
      return w / static_cast<double>(p.set("tip").nodes.size()) / timo;
    };
    SpringsVolumeModel sv(p.mesh, p.material);
    const double ratio = tip(sv), ratio_b = tip(*make_model(p.mesh, p.material));
    std::cout << "[measured] r = " << r << ": tip / Timoshenko = " << ratio << " (Baudet "
              << ratio_b << ")\n";
    EXPECT_NEAR(ratio, expect[r - 1], 1e-3);
    EXPECT_NEAR(ratio_b, baudet[r - 1], 1e-3);
  }
}

TEST(SpringsVolume, UniformDilationEnergyAndNegativeKappaLimit) {
  // Under x = s X every spring stretches by s and J = s^3, so for any brick shape and any tau
  // W(s) = V [15 mu / 2 (s - 1)^2 + kappa_v / 2 (s^3 - 1)^2] (sum_s k l^2 = 15 mu V0 from the
  // isotropy equations). Checked to 1e-12 relative (round-off). With kappa_v < 0 (nu < 1/4) the
  // dilation stiffness W''(s) = V [15 mu + 3 kappa_v (5 s^4 - 2 s)] vanishes at
  // 5 s^4 - 2 s = 5 mu / |kappa_v|: s_c = 1.018 (nu = -0.5), 1.095 (nu = 0). The model's
  // u^T K(s X) u (u = X, = W'') changes sign there (+-0.1 %); none for nu >= 1/4 up to s = 2.
  const auto m = block(2, 2, 2, Eigen::Vector3d(0.5, 0.6, 0.4));
  const double E = 1000, V = 8 * 0.12;
  for (double nu : kNus) {
    SpringsVolumeModel model(m, mesh::Material{E, nu, 0.0});
    const double mu = mu_of(E, nu), kv = model.kappa_v();
    const Eigen::VectorXd X = model.rest_positions();
    for (double sc : {0.8, 0.95, 1.05, 1.3}) {
      const double W =
          V * (7.5 * mu * (sc - 1) * (sc - 1) + 0.5 * kv * std::pow(sc * sc * sc - 1, 2));
      EXPECT_NEAR(model.energy(sc * X), W, 1e-12 * std::abs(W)) << "nu " << nu << " s " << sc;
    }
    const auto stiff = [&](double sc) { return X.dot(model.tangent(sc * X) * X); };
    if (kv >= 0) {
      for (double sc : {1.0, 1.5, 2.0}) EXPECT_GT(stiff(sc), 0) << "nu " << nu << " s " << sc;
      continue;
    }
    double lo = 1, hi = 2;  // bisection on 5 s^4 - 2 s = 5 mu / |kappa_v|
    for (int it = 0; it < 60; ++it) {
      const double mid = 0.5 * (lo + hi);
      (5 * std::pow(mid, 4) - 2 * mid < 5 * mu / -kv ? lo : hi) = mid;
    }
    std::cout << "[measured] nu " << nu << ": dilation stiffness vanishes at s_c = " << lo
              << " (J = " << lo * lo * lo << ")\n";
    EXPECT_GT(stiff(lo * 0.999), 0) << "nu " << nu;
    EXPECT_LT(stiff(lo * 1.001), 0) << "nu " << nu;
  }
}

TEST(SpringsVolume, VelocityVerletConservesEnergy) {
  // 2 x 2 x 2 block of 0.5 x 0.6 x 0.4 bricks, free, nu = 0.1 (kappa_v < 0), released from rest
  // from a random +-3 % (of 0.4 m) nodal perturbation: finite-amplitude nonlinear vibration.
  // Velocity Verlet is symplectic: it conserves a modified energy, for a linear mode
  // p^2/2 + w^2 q^2 (1 - (w dt)^2 / 4) / 2, so E oscillates by at most (w dt)^2 / 4 / (1 -
  // (w dt)^2 / 4) relative, without drift. dt = 0.2 x the Gershgorin stable step 2 / w_G
  // (w_G >= w_max): w_max dt <= 0.4, bound 0.042. Halving dt must cut the error by 4 (second
  // order; 3..5 allowed) and the mean over the last 50 steps stays within the bound (no drift).
  const auto m = block(2, 2, 2, Eigen::Vector3d(0.5, 0.6, 0.4));
  SpringsVolumeModel model(m, mesh::Material{1000.0, 0.1, 1000.0});
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-0.012, 0.012);
  Eigen::VectorXd x0 = model.rest_positions();
  for (Eigen::Index d = 0; d < x0.size(); ++d) x0(d) += U(rng);
  const Eigen::VectorXd f0 = Eigen::VectorXd::Zero(x0.size());
  const auto run = [&](double frac, int steps, double& drift) {
    DynamicsOptions o;
    o.integrator = Integrator::velocity_verlet;
    o.dt = frac * stable_time_step(model, {});
    o.steps = steps;
    DynamicsProblem released = DynamicsProblem::held({}, f0);
    released.x0 = x0;
    const DynamicsResult r = simulate(model, released, o);
    const double E0 = r.total_energy.front();
    double err = 0, tail = 0;
    for (double e : r.total_energy) err = std::max(err, std::abs(e - E0) / E0);
    for (size_t k = r.total_energy.size() - 50; k < r.total_energy.size(); ++k)
      tail += r.total_energy[k] / 50;
    drift = std::abs(tail - E0) / E0;
    return err;
  };
  double drift1 = 0, drift2 = 0;
  const double e1 = run(0.2, 400, drift1), e2 = run(0.1, 800, drift2);
  std::cout << "[measured] max |E - E0| / E0 = " << e1 << " (dt), " << e2 << " (dt / 2), ratio "
            << e1 / e2 << "; tail drift " << drift1 << ", " << drift2 << "\n";
  EXPECT_LE(e1, 0.042);
  EXPECT_GT(e1 / e2, 3.0);
  EXPECT_LT(e1 / e2, 5.0);
  EXPECT_LE(drift1, e1);
  EXPECT_LE(drift2, e2);
}

TEST(SpringsVolume, ResultsDoNotDependOnThreadCount) {
  // 10 x 10 x 10 bricks: enough for the scatter phases to fork. Forces, energy and tangent are
  // bitwise equal on 1 and 2 threads.
  const auto m = block(10, 10, 10, Eigen::Vector3d(0.1, 0.12, 0.08));
  SpringsVolumeModel model(m, mesh::Material{1000.0, 0.2, 1.0});
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-0.005, 0.005);
  Eigen::VectorXd x = model.rest_positions();
  for (Eigen::Index d = 0; d < x.size(); ++d) x(d) += U(rng);
  const int saved = omp_get_max_threads();
  omp_set_num_threads(1);
  const Eigen::VectorXd f1 = model.forces(x);
  const double W1 = model.energy(x);
  const SparseMatrix K1 = model.tangent(x);
  omp_set_num_threads(2);
  const Eigen::VectorXd f2 = model.forces(x);
  const double W2 = model.energy(x);
  const SparseMatrix K2 = model.tangent(x);
  omp_set_num_threads(saved);
  EXPECT_EQ(W1, W2);
  EXPECT_TRUE((f1.array() == f2.array()).all());
  ASSERT_EQ(K1.nonZeros(), K2.nonZeros());
  for (Eigen::Index t = 0; t < K1.nonZeros(); ++t)
    ASSERT_EQ(K1.valuePtr()[t], K2.valuePtr()[t]) << "entry " << t;
}

}  // namespace
}  // namespace mssfem::mss
