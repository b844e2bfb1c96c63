// springs-volume: closed-form isotropic brick springs plus the exact trilinear volume energy
// (docs/models.md, section springs-volume; derivation in docs/models_springs_volume.md).
#include "mssfem/mss/forces/springs_volume.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "forces/tangent_pattern.hpp"

namespace mssfem::mss {

namespace tl = mesh::trilinear;

namespace {

// Bricks per scatter phase from which forces / tangent blocks are spread over the threads (a
// brick's volume Hessian costs about as much as 100 spring blocks).
constexpr int kMinParallelBricks = 256;

void check_fraction(double f, const std::string& who) {
  if (!(f >= 0 && f <= 1)) {
    throw InputError(who + ": tau_fraction = " + std::to_string(f) + "; must lie in [0, 1]");
  }
}

std::string sizes_text(const Eigen::Vector3d& L) {
  std::ostringstream os;
  os << L.x() << " x " << L.y() << " x " << L.z() << " m";
  return os.str();
}

/// Closed form (docs/models_springs_volume.md, eq. S1-S5) with u_i = 1/L_i^2 and t = tau / mu:
///   t = t_lo + f (t_hi - t_lo),  t_lo = max(0, max_i u_i (u_j + u_k - 3 u_i)),
///   t_hi = min_{i<j} u_i u_j     (every stiffness >= 0 iff t_lo <= t <= t_hi; f = tau_fraction)
///   k_i     = mu V0 / 4 (3 u_i - u_j - u_k + t / u_i)  edges along i
///   k_f,k   = mu V0 / 4 (L_i^2 + L_j^2)(u_i u_j - t)    diagonals of the faces normal to k
///   k_body  = mu V0 / 4 t D^2,   kappa_v = lambda - mu.
/// `who` prefixes the InputError of an inadmissible aspect ratio (L_max / L_min > sqrt 3).
VolumeBrickStiffness brick_stiffness(const Eigen::Vector3d& L, double E, double nu,
                                     double tau_fraction, const std::string& who) {
  if (!L.allFinite() || !(L.minCoeff() > 0)) {
    throw InputError(who + ": sizes " + sizes_text(L) + " must all be finite and > 0");
  }
  const double Lmax = L.maxCoeff(), Lmin = L.minCoeff();
  // Admissible iff L_max^2 <= 3 L_min^2 (the face spanned by the two largest sizes keeps
  // k_f >= 0); the factor 1 + 1e-12 accepts the limit itself despite round-off in the sizes.
  if (Lmax * Lmax > 3 * Lmin * Lmin * (1 + 1e-12)) {
    std::ostringstream os;
    os << who << " (sizes " << sizes_text(L) << ") has aspect ratio L_max / L_min = " << Lmax / Lmin
       << " above the springs-volume limit sqrt(3) = " << kSpringsVolumeMaxAspect
       << ": the diagonals of the face spanned by its two largest sizes would need a negative "
          "stiffness; split the brick so that L_max / L_min <= sqrt(3)";
    throw InputError(os.str());
  }
  const mesh::Material material{E, nu};
  const double mu = material.mu(), lambda = material.lambda();
  const double V0 = L.prod();
  const Eigen::Vector3d u = L.cwiseAbs2().cwiseInverse();
  double t_lo = 0, t_hi = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    t_lo = std::max(t_lo, u(i) * (u(j) + u(k) - 3 * u(i)));
    t_hi = std::min(t_hi, u(j) * u(k));
  }
  const double t = t_lo + tau_fraction * std::max(0.0, t_hi - t_lo);
  VolumeBrickStiffness s;
  for (int i = 0; i < 3; ++i) {
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    // Both are >= 0 by the choice of t and the aspect check, up to round-off (clamped).
    s.k_edge(i) = std::max(0.0, mu * V0 / 4 * (3 * u(i) - u(j) - u(k) + t / u(i)));
    s.k_face(i) = std::max(0.0, mu * V0 / 4 * (L(j) * L(j) + L(k) * L(k)) * (u(j) * u(k) - t));
  }
  s.k_body = mu * V0 / 4 * t * L.squaredNorm();
  s.kappa_v = lambda - mu;
  return s;
}

// Corner a of the brick, local pairs: 12 edges (4 per axis), 12 face diagonals (4 per normal
// axis: 2 faces x 2 diagonals), 4 body diagonals.
struct LocalSpring {
  int a, b;
  int kind;  // 0 edge, 1 face diagonal, 2 body diagonal
  int axis;  // edge axis, face normal axis
};
std::array<LocalSpring, 28> local_springs() {
  std::array<LocalSpring, 28> s{};
  int n = 0;
  for (int i = 0; i < 3; ++i)
    for (int c = 0; c < 8; ++c)
      if (!((c >> i) & 1)) s[static_cast<size_t>(n++)] = {c, c | (1 << i), 0, i};
  for (int k = 0; k < 3; ++k) {
    const int bi = 1 << ((k + 1) % 3), bj = 1 << ((k + 2) % 3);
    for (int side = 0; side < 2; ++side) {
      const int base = side << k;
      s[static_cast<size_t>(n++)] = {base, base | bi | bj, 1, k};
      s[static_cast<size_t>(n++)] = {base | bi, base | bj, 1, k};
    }
  }
  for (int c = 0; c < 4; ++c) s[static_cast<size_t>(n++)] = {c, 7 - c, 2, -1};
  return s;
}

}  // namespace

VolumeBrickStiffness springs_volume_stiffness(const Eigen::Vector3d& L, double E, double nu,
                                              double tau_fraction) {
  mesh::validate_elastic({E, nu}, "springs_volume_stiffness");
  check_fraction(tau_fraction, "springs_volume_stiffness");
  return brick_stiffness(L, E, nu, tau_fraction, "springs_volume_stiffness: brick");
}

SpringSet springs_volume_springs(const mesh::HexMesh& mesh, double E, double nu,
                                 double tau_fraction) {
  mesh::validate_elastic({E, nu}, "springs_volume_springs");
  check_fraction(tau_fraction, "springs_volume_springs");
  validate_bricks(mesh);
  static const std::array<LocalSpring, 28> kLocal = local_springs();
  std::vector<VolumeBrickStiffness> st;
  st.reserve(static_cast<size_t>(mesh.num_bricks()));
  for (int b = 0; b < mesh.num_bricks(); ++b)
    st.push_back(brick_stiffness(mesh.sizes.row(b).transpose(), E, nu, tau_fraction,
                                 "springs_volume_springs: brick " + std::to_string(b)));
  std::vector<std::array<int, 2>> pairs;
  for (const LocalSpring& l : kLocal) pairs.push_back({l.a, l.b});
  return brick_pair_springs(mesh, pairs, [&](int b, int i) {
    const LocalSpring& l = kLocal[static_cast<size_t>(i)];
    const VolumeBrickStiffness& k = st[static_cast<size_t>(b)];
    return l.kind == 0 ? k.k_edge(l.axis) : l.kind == 1 ? k.k_face(l.axis) : k.k_body;
  });
}

double volume_energy(const BrickPositions& x, double V0, double kappa_v) {
  const double dJ = tl::volume(x) / V0 - 1;
  return 0.5 * kappa_v * V0 * dJ * dJ;
}

BrickVector volume_energy_gradient(const BrickPositions& x, double V0, double kappa_v) {
  BrickVector g;
  const double J = tl::volume_and_gradient(x, g) / V0;
  return kappa_v * (J - 1) * g;
}

BrickMatrix volume_energy_hessian(const BrickPositions& x, double V0, double kappa_v) {
  BrickVector g;
  const double J = tl::volume_and_gradient(x, g) / V0;
  return (kappa_v / V0) * (g * g.transpose()) + (kappa_v * (J - 1)) * tl::volume_hessian(x);
}

// ---------------------------------------------------------------------------------------------

SpringsVolumeModel::SpringsVolumeModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                                       double tau_fraction)
    : bricks_(mesh.bricks) {
  mesh::validate(material);
  validate_bricks(mesh);
  Eigen::VectorXd m = lumped_masses(mesh, material.rho);
  springs_ = std::make_unique<MassSpringModel>(
      mesh.nodes, springs_volume_springs(mesh, material.E, material.nu, tau_fraction),
      std::move(m));
  kappa_v_ = material.lambda() - material.mu();
  // V0 from the rest corners (equal to the sizes' product to validate_bricks' 1e-9): the rest
  // state then has J = 1 exactly and carries no volume force.
  V0_.resize(num_bricks());
  for (int b = 0; b < num_bricks(); ++b) V0_(b) = tl::volume(corners(rest_positions(), b));
  schedule_ = std::make_unique<ScatterSchedule>(scatter::schedule_items(
      num_nodes(), num_bricks(), 8, [this](int e, int a) { return bricks_(e, a); }));
}

SpringsVolumeModel::~SpringsVolumeModel() = default;

void SpringsVolumeModel::check_size(const Eigen::VectorXd& x) const {
  if (x.size() != 3 * static_cast<Eigen::Index>(num_nodes())) {
    throw InputError("SpringsVolumeModel: position vector has " + std::to_string(x.size()) +
                     " entries, expected " + std::to_string(3 * num_nodes()));
  }
}

BrickPositions SpringsVolumeModel::corners(const Eigen::VectorXd& x, int b) const {
  BrickPositions X;
  for (int a = 0; a < 8; ++a) X.row(a) = x.segment<3>(3 * bricks_(b, a)).transpose();
  return X;
}

double SpringsVolumeModel::checked_ratio(const Eigen::VectorXd& x, int b) const {
  const double J = tl::volume(corners(x, b)) / V0_(b);
  if (!std::isfinite(J) || !(J > 0)) {
    std::ostringstream os;
    os << "springs-volume: brick " << b << " collapsed or inverted: volume ratio J = V / V0 = " << J
       << " (V0 = " << V0_(b) << " m^3); the volume energy needs J > 0";
    throw SolverError(os.str());
  }
  return J;
}

double SpringsVolumeModel::ratio_and_gradient(const Eigen::VectorXd& x, int b, BrickPositions& X,
                                              BrickVector& dV) const {
  X = corners(x, b);
  const double J = tl::volume_and_gradient(X, dV) / V0_(b);
  if (!std::isfinite(J) || !(J > 0)) checked_ratio(x, b);
  return J;
}

Eigen::VectorXd SpringsVolumeModel::volume_ratios(const Eigen::VectorXd& x) const {
  check_size(x);
  Eigen::VectorXd J(num_bricks());
  for (int b = 0; b < num_bricks(); ++b) J(b) = tl::volume(corners(x, b)) / V0_(b);
  return J;
}

double SpringsVolumeModel::energy(const Eigen::VectorXd& x) const {
  check_size(x);
  const int B = num_bricks();
  Eigen::VectorXd J(B);
#pragma omp parallel for schedule(static) if (B > 4 * kMinParallelBricks)
  for (int b = 0; b < B; ++b) J(b) = tl::volume(corners(x, b)) / V0_(b);
  // Summed in brick order (independent of the thread count); the first bad brick throws.
  double W = springs_->energy(x);
  for (int b = 0; b < B; ++b) {
    if (!std::isfinite(J(b)) || !(J(b) > 0)) checked_ratio(x, b);
    W += 0.5 * kappa_v_ * V0_(b) * (J(b) - 1) * (J(b) - 1);
  }
  return W;
}

Eigen::VectorXd SpringsVolumeModel::forces(const Eigen::VectorXd& x) const {
  check_size(x);
  Eigen::VectorXd f = springs_->spring_forces(x);
  scatter::for_each_scheduled(
      *schedule_,
      [&](int e) {
        BrickPositions X;
        BrickVector g;
        const double J = ratio_and_gradient(x, e, X, g);
        g *= kappa_v_ * (J - 1);  // dW_v/dx
        for (int a = 0; a < 8; ++a) f.segment<3>(3 * bricks_(e, a)) -= g.segment<3>(3 * a);
      },
      kMinParallelBricks);
  return f;
}

SparseMatrix SpringsVolumeModel::tangent(const Eigen::VectorXd& x) const {
  SparseMatrix K;
  tangent_into(x, K);
  return K;
}

void SpringsVolumeModel::tangent_into(const Eigen::VectorXd& x, SparseMatrix& K) const {
  check_size(x);
  springs_->tangent_into(x, K);  // fixed pattern: every corner pair of a brick has a spring
  const int* outer = K.outerIndexPtr();
  const int* inner = K.innerIndexPtr();
  std::call_once(pos_once_, [&] {
    std::vector<int> pos(64 * static_cast<size_t>(num_bricks()));
    for (int e = 0; e < num_bricks(); ++e)
      for (int c = 0; c < 8; ++c) {
        const int col = 3 * bricks_(e, c);
        for (int a = 0; a < 8; ++a) {
          const int* lo = inner + outer[col];
          const int* hi = inner + outer[col + 1];
          const int* it = std::lower_bound(lo, hi, 3 * bricks_(e, a));
          if (it == hi || *it != 3 * bricks_(e, a))
            throw std::logic_error("SpringsVolumeModel: corner pair missing from the pattern");
          pos[64 * static_cast<size_t>(e) + static_cast<size_t>(8 * a + c)] =
              static_cast<int>(it - lo) / 3;
        }
      }
    block_pos_ = std::move(pos);
  });
  double* val = K.valuePtr();
  scatter::for_each_scheduled(
      *schedule_,
      [&](int e) {
        BrickPositions X;
        BrickVector g;
        const double J = ratio_and_gradient(x, e, X, g);
        // d2W_v/dx2 = kappa_v / V0 g g^T + kappa_v (J - 1) d2V/dx2
        BrickMatrix H = (kappa_v_ / V0_(e)) * (g * g.transpose());
        if (J != 1) H += (kappa_v_ * (J - 1)) * tl::volume_hessian(X);
        const int* pos = &block_pos_[64 * static_cast<size_t>(e)];
        for (int c = 0; c < 8; ++c) {
          const int col0 = 3 * bricks_(e, c);
          for (int a = 0; a < 8; ++a)
            for (int cc = 0; cc < 3; ++cc) {
              double* v = val + outer[col0 + cc] + 3 * pos[8 * a + c];
              for (int r = 0; r < 3; ++r) v[r] += H(3 * a + r, 3 * c + cc);
            }
        }
      },
      kMinParallelBricks);
}

std::unique_ptr<ForceModel> make_springs_volume_model(const mesh::HexMesh& mesh,
                                                      const mesh::Material& material) {
  return std::make_unique<SpringsVolumeModel>(mesh, material);
}

}  // namespace mssfem::mss
