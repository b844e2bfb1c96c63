// 8-node brick finite elements (Q1, Q1 + incompatible modes, B-bar) and their linear ForceModel.
#include "mssfem/models/brick_fem.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"

namespace mssfem::models {
namespace {

namespace tl = mesh::trilinear;

using Grad8 = Eigen::Matrix<double, 8, 3>;  // row a: gradient of N_a (reference or physical)
using Elasticity = Eigen::Matrix<double, 6, 6>;

/// Isotropic Hooke matrix in Voigt notation with engineering shears: D = lambda m m^T + mu
/// diag(2, 2, 2, 1, 1, 1), m = (1 1 1 0 0 0).
Elasticity hooke(const mesh::Material& material) {
  const double lambda = material.lambda(), mu = material.mu();
  Elasticity D = Elasticity::Zero();
  D.topLeftCorner<3, 3>().setConstant(lambda);
  for (int i = 0; i < 3; ++i) {
    D(i, i) += 2 * mu;
    D(i + 3, i + 3) = mu;
  }
  return D;
}

/// Strain rows of a vector field g N_c e_r in columns c .. c+2 of B (g = grad N_c):
/// eps = (u_x,x, u_y,y, u_z,z, u_x,y + u_y,x, u_y,z + u_z,y, u_z,x + u_x,z).
template <int Cols>
void set_strain(Eigen::Matrix<double, 6, Cols>& B, int c, const Eigen::Vector3d& g) {
  B(0, c) = g(0);
  B(1, c + 1) = g(1);
  B(2, c + 2) = g(2);
  B(3, c) = g(1);
  B(3, c + 1) = g(0);
  B(4, c + 1) = g(2);
  B(4, c + 2) = g(1);
  B(5, c) = g(2);
  B(5, c + 2) = g(0);
}

/// Jacobian J(j, i) = dx_i/dxi_j = sum_a dN_a/dxi_j X_ai (trilinear::xi_jacobian); throws
/// unless det J > 0 and finite.
Eigen::Matrix3d jacobian(const Grad8& dN_dxi, const BrickNodes& X, const char* where, double& det) {
  const Eigen::Matrix3d J = tl::xi_jacobian(dN_dxi, X);
  det = J.determinant();
  if (!std::isfinite(det) || !(det > 0)) {
    std::ostringstream msg;
    msg << "brick_stiffness: det J = " << det << " at " << where
        << " (must be > 0 and finite: the brick is inverted or degenerate, or its corners are "
           "not in the order a = sx + 2 sy + 4 sz)";
    throw InputError(msg.str());
  }
  return J;
}

/// Physical gradients and det J at the 8 points of the 2x2x2 rule on [-1,1]^3 (trilinear.hpp:
/// g = gx + 2 gy + 4 gz, weight 1).
struct GaussData {
  Grad8 dN_dx[8];
  double det[8];
  Eigen::Vector3d xi[8];
};

GaussData gauss_data(const BrickNodes& X) {
  static const char* const names[8] = {"Gauss point 0", "Gauss point 1", "Gauss point 2",
                                       "Gauss point 3", "Gauss point 4", "Gauss point 5",
                                       "Gauss point 6", "Gauss point 7"};
  GaussData d;
  for (int g = 0; g < 8; ++g) {
    d.xi[g] = tl::gauss_point_xi(g);
    const Grad8& dN_dxi = tl::xi_gauss_gradients()[static_cast<size_t>(g)];
    const Eigen::Matrix3d J = jacobian(dN_dxi, X, names[g], d.det[g]);
    // dN/dxi_j = sum_i dN/dx_i J(j, i), so dN/dx = dN/dxi J^-T.
    d.dN_dx[g] = dN_dxi * J.inverse().transpose();
  }
  return d;
}

}  // namespace

BrickMatrix brick_stiffness(const BrickNodes& X, double E, double nu, BrickFormulation f) {
  const mesh::Material material{E, nu};
  mesh::validate_elastic(material, "brick_stiffness");
  const Elasticity D = hooke(material);
  const GaussData gp = gauss_data(X);  // weights 1 (2-point rule in each direction)

  // B-bar: mean gradients bbar_a = (1/V) int grad N_a dV (Hughes 1980, mean dilatation).
  Grad8 mean_grad = Grad8::Zero();
  if (f == BrickFormulation::q1_bbar) {
    double V = 0;
    for (int g = 0; g < 8; ++g) {
      mean_grad += gp.det[g] * gp.dN_dx[g];
      V += gp.det[g];
    }
    mean_grad /= V;
  }

  // Incompatible modes (Wilson et al. 1973) with Taylor's correction (Taylor, Beresford &
  // Wilson 1976): grad P_k = (det J0 / det J) dP_k/dxi J0^-T, P_k = 1 - xi_k^2, so that
  // int grad P_k dV = det J0 J0^-T int dP_k/dxi dxi = 0 for every brick shape.
  Eigen::Matrix3d J0_invT = Eigen::Matrix3d::Identity();
  double det0 = 1;
  if (f == BrickFormulation::q1i) {
    const Eigen::Matrix3d J0 =
        jacobian(tl::xi_gradients(Eigen::Vector3d::Zero()), X, "the element centre", det0);
    J0_invT = J0.inverse().transpose();
  }

  BrickMatrix K = BrickMatrix::Zero();
  Eigen::Matrix<double, 24, 9> Kua = Eigen::Matrix<double, 24, 9>::Zero();
  Eigen::Matrix<double, 9, 9> Kaa = Eigen::Matrix<double, 9, 9>::Zero();
  for (int g = 0; g < 8; ++g) {
    Eigen::Matrix<double, 6, 24> B = Eigen::Matrix<double, 6, 24>::Zero();
    for (int a = 0; a < 8; ++a) set_strain(B, 3 * a, gp.dN_dx[g].row(a).transpose());
    if (f == BrickFormulation::q1_bbar) {
      // Bbar_a = B_a + 1/3 m (bbar_a - b_a)^T: the dilatation rows replaced by the mean ones.
      for (int a = 0; a < 8; ++a) {
        const Eigen::RowVector3d d = (mean_grad.row(a) - gp.dN_dx[g].row(a)) / 3;
        for (int i = 0; i < 3; ++i) B.block<1, 3>(i, 3 * a) += d;
      }
    }
    const double w = gp.det[g];
    const Eigen::Matrix<double, 6, 24> DB = D * B;
    K.noalias() += w * B.transpose() * DB;
    if (f == BrickFormulation::q1i) {
      Eigen::Matrix<double, 6, 9> Ba = Eigen::Matrix<double, 6, 9>::Zero();
      const double scale = det0 / w;
      for (int k = 0; k < 3; ++k) {
        // dP_k/dxi = -2 xi_k e_k (row); mode k of component r is internal DOF 3 k + r.
        const Eigen::Vector3d grad = scale * (-2 * gp.xi[g](k)) * J0_invT.row(k).transpose();
        set_strain(Ba, 3 * k, grad);
      }
      Kua.noalias() += w * DB.transpose() * Ba;
      Kaa.noalias() += w * Ba.transpose() * D * Ba;
    }
  }
  if (f == BrickFormulation::q1i) {
    // Static condensation of the internal DOFs: K = Kuu - Kua Kaa^-1 Kau.
    const Eigen::LLT<Eigen::Matrix<double, 9, 9>> llt(Kaa);
    if (llt.info() != Eigen::Success)
      throw InputError(
          "brick_stiffness: the incompatible-mode block Kaa is not positive definite"
          " (degenerate brick)");
    const Eigen::Matrix<double, 9, 24> KaaInvKau = llt.solve(Kua.transpose());
    K.noalias() -= Kua * KaaInvKau;
  }
  return K;
}

// ---------------------------------------------------------------------------------------------
// LinearBrickModel

namespace {

/// Element matrices by brick shape: corners relative to corner 0, equal to 1e-12 of the brick
/// size. Keyed by the coordinates rounded to 1e-6 of the size; a shape that rounds differently
/// only costs a recomputation. At most kCapacity shapes are kept (a distorted mesh has one per
/// brick and gains nothing from caching).
class ShapeCache {
 public:
  static constexpr size_t kCapacity = 4096;

  /// Cached matrix of the shape, or null.
  const BrickMatrix* find(const BrickNodes& rel, double size, std::uint64_t& key) const {
    key = hash(rel, size);
    const auto range = index_.equal_range(key);
    for (auto it = range.first; it != range.second; ++it) {
      const Entry& e = entries_[it->second];
      if ((e.rel - rel).cwiseAbs().maxCoeff() <= 1e-12 * size) return &e.K;
    }
    return nullptr;
  }
  void insert(std::uint64_t key, const BrickNodes& rel, const BrickMatrix& K) {
    if (entries_.size() >= kCapacity) return;
    index_.emplace(key, entries_.size());
    entries_.push_back(Entry{rel, K});
  }

 private:
  struct Entry {
    BrickNodes rel;
    BrickMatrix K;
  };
  static std::uint64_t hash(const BrickNodes& rel, double size) {
    const double quantum = 1e-6 * size;
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the rounded coordinates
    for (Eigen::Index i = 0; i < rel.size(); ++i) {
      const double q = std::round(rel.data()[i] / quantum);
      h = (h ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(q))) * 1099511628211ull;
    }
    return h;
  }
  std::unordered_multimap<std::uint64_t, size_t> index_;
  std::vector<Entry> entries_;
};

std::string brick_prefix(int b) {
  return "LinearBrickModel: brick " + std::to_string(b) + ": ";
}

}  // namespace

BrickElementModel::BrickElementModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                                     const std::string& who) {
  mesh::validate(material);
  const int N = mesh.num_nodes(), B = mesh.num_bricks();
  if (N == 0 || B == 0) throw InputError(who + ": the mesh has no nodes or no bricks");
  if (!mesh.nodes.allFinite()) throw InputError(who + ": non-finite node coordinate");
  for (int b = 0; b < B; ++b)
    for (int a = 0; a < 8; ++a)
      if (mesh.bricks(b, a) < 0 || mesh.bricks(b, a) >= N)
        throw InputError(who + ": brick " + std::to_string(b) + ": corner " + std::to_string(a) +
                         " is node " + std::to_string(mesh.bricks(b, a)) + ", outside [0, " +
                         std::to_string(N) + ")");
  rest_ = mss::flatten(mesh.nodes);
  masses_ = mss::lumped_masses(mesh, material.rho);
}

LinearBrickModel::LinearBrickModel(const mesh::HexMesh& mesh, const mesh::Material& material,
                                   BrickFormulation f)
    : BrickElementModel(mesh, material, "LinearBrickModel"), formulation_(f) {
  const int N = mesh.num_nodes(), B = mesh.num_bricks();

  // Sparsity pattern by node blocks: node n's neighbours (nodes sharing a brick, sorted) give
  // column 3 n + c the rows 3 m + r, m in nbr(n), r = 0..2.
  const auto un = [](int i) { return static_cast<size_t>(i); };
  std::vector<int> inc_ptr(un(N) + 1, 0), inc;  // node -> incident bricks (CSR)
  for (int b = 0; b < B; ++b)
    for (int a = 0; a < 8; ++a) ++inc_ptr[un(mesh.bricks(b, a)) + 1];
  for (int n = 0; n < N; ++n) inc_ptr[un(n) + 1] += inc_ptr[un(n)];
  inc.resize(un(inc_ptr[un(N)]));
  {
    std::vector<int> fill(inc_ptr.begin(), inc_ptr.end() - 1);
    for (int b = 0; b < B; ++b)
      for (int a = 0; a < 8; ++a) inc[un(fill[un(mesh.bricks(b, a))]++)] = b;
  }
  std::vector<std::int64_t> nbr_ptr(un(N) + 1, 0);
  std::vector<int> nbr;
  nbr.reserve(un(27 * N));
  std::vector<int> tmp;
  for (int n = 0; n < N; ++n) {
    tmp.clear();
    for (int i = inc_ptr[un(n)]; i < inc_ptr[un(n) + 1]; ++i)
      for (int a = 0; a < 8; ++a) tmp.push_back(mesh.bricks(inc[un(i)], a));
    if (tmp.empty()) tmp.push_back(n);  // an unused node keeps its (zero) diagonal
    std::sort(tmp.begin(), tmp.end());
    tmp.erase(std::unique(tmp.begin(), tmp.end()), tmp.end());
    nbr.insert(nbr.end(), tmp.begin(), tmp.end());
    nbr_ptr[un(n) + 1] = static_cast<std::int64_t>(nbr.size());
  }
  const std::int64_t nnz = 9 * nbr_ptr[un(N)];
  if (nnz > std::numeric_limits<int>::max())
    throw InputError("LinearBrickModel: " + std::to_string(nnz) +
                     " stiffness nonzeros exceed the 32-bit index range");
  const int ndof = 3 * N;
  K_.resize(ndof, ndof);
  K_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  int* outer = K_.outerIndexPtr();
  int* inner = K_.innerIndexPtr();
  double* val = K_.valuePtr();
  for (int n = 0; n < N; ++n) {
    const std::int64_t base = 9 * nbr_ptr[un(n)], deg = nbr_ptr[un(n) + 1] - nbr_ptr[un(n)];
    for (int c = 0; c < 3; ++c) {
      const std::int64_t start = base + 3 * c * deg;
      outer[3 * n + c] = static_cast<int>(start);
      for (std::int64_t k = 0; k < deg; ++k)
        for (int r = 0; r < 3; ++r)
          inner[start + 3 * k + r] = 3 * nbr[static_cast<size_t>(nbr_ptr[un(n)] + k)] + r;
    }
  }
  outer[ndof] = static_cast<int>(nnz);
  std::fill(val, val + nnz, 0.0);

  // Scatter the element matrices, each symmetrized so that K is exactly symmetric.
  ShapeCache cache;
  BrickMatrix Ke;
  for (int b = 0; b < B; ++b) {
    BrickNodes rel;
    for (int a = 0; a < 8; ++a)
      rel.row(a) = mesh.nodes.row(mesh.bricks(b, a)) - mesh.nodes.row(mesh.bricks(b, 0));
    const double size = rel.cwiseAbs().maxCoeff();
    std::uint64_t key = 0;
    const BrickMatrix* cached = size > 0 ? cache.find(rel, size, key) : nullptr;
    if (cached) {
      Ke = *cached;
    } else {
      try {
        Ke = brick_stiffness(rel, material.E, material.nu, f);
      } catch (const InputError& e) {
        throw InputError(brick_prefix(b) + e.what());
      }
      Ke = 0.5 * (Ke + Ke.transpose()).eval();
      ++element_evaluations_;
      if (size > 0) cache.insert(key, rel, Ke);
    }
    for (int bb = 0; bb < 8; ++bb) {
      const int n = mesh.bricks(b, bb);
      const int* first = nbr.data() + nbr_ptr[un(n)];
      const int* last = nbr.data() + nbr_ptr[un(n) + 1];
      const std::int64_t base = 9 * nbr_ptr[un(n)], deg = last - first;
      for (int a = 0; a < 8; ++a) {
        const std::int64_t k = std::lower_bound(first, last, mesh.bricks(b, a)) - first;
        for (int c = 0; c < 3; ++c)
          for (int r = 0; r < 3; ++r)
            val[base + 3 * c * deg + 3 * k + r] += Ke(3 * a + r, 3 * bb + c);
      }
    }
  }
}

Eigen::VectorXd LinearBrickModel::displacement(const Eigen::VectorXd& x) const {
  if (x.size() != rest_.size())
    throw std::invalid_argument("LinearBrickModel: x has " + std::to_string(x.size()) +
                                " entries, expected " + std::to_string(rest_.size()));
  return x - rest_;
}

double LinearBrickModel::energy(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd u = displacement(x);
  return 0.5 * u.dot(K_ * u);
}

mss::SparseMatrix LinearBrickModel::tangent(const Eigen::VectorXd& x) const {
  displacement(x);
  return K_;
}

void LinearBrickModel::tangent_into(const Eigen::VectorXd& x, mss::SparseMatrix& K) const {
  displacement(x);
  if (K.rows() == K_.rows() && K.cols() == K_.cols() && K.isCompressed() &&
      K.nonZeros() == K_.nonZeros()) {
    std::copy(K_.valuePtr(), K_.valuePtr() + K_.nonZeros(), K.valuePtr());
    std::copy(K_.innerIndexPtr(), K_.innerIndexPtr() + K_.nonZeros(), K.innerIndexPtr());
    std::copy(K_.outerIndexPtr(), K_.outerIndexPtr() + K_.outerSize() + 1, K.outerIndexPtr());
  } else {
    K = K_;
  }
}

Eigen::VectorXd LinearBrickModel::energy_gradient(const Eigen::VectorXd& x) const {
  return K_ * displacement(x);
}

std::unique_ptr<mss::ForceModel> make_brick_fem_model(const mesh::HexMesh& mesh,
                                                      const mesh::Material& material,
                                                      BrickFormulation f) {
  return std::make_unique<LinearBrickModel>(mesh, material, f);
}

}  // namespace mssfem::models
