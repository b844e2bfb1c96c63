// The total-Lagrangian trilinear brick with a hyperelastic law (brick_svk.hpp) and the registry
// entry of its St. Venant-Kirchhoff variant.
#include "mssfem/models/brick_svk.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {
namespace {

constexpr const char* kWho = "HyperelasticBrickModel: ";

using ElementMatrix = Eigen::Matrix<double, 24, 24, Eigen::RowMajor>;

std::string brick_prefix(int b) {
  return kWho + std::string("brick ") + std::to_string(b);
}

size_t un(int i) {
  return static_cast<size_t>(i);
}

}  // namespace

HyperelasticBrickModel::HyperelasticBrickModel(const mesh::HexMesh& mesh,
                                               const mesh::Material& material,
                                               materials::HyperelasticLaw law)
    : BrickElementModel(mesh, material, "HyperelasticBrickModel"),
      law_(law),
      lame_(materials::lame(material)) {
  const int N = mesh.num_nodes(), B = mesh.num_bricks();
  bricks_ = mesh.bricks;

  // Reference gradients dN/dX = dN/dxi J^-T and weights det J at the 8 points q of the 2x2x2
  // rule on [-1,1]^3 (mesh/trilinear.hpp).
  const auto& dN_dxi = mesh::trilinear::xi_gauss_gradients();
  grad_.resize(8 * un(B));
  weight_.resize(8 * un(B));
  for (int b = 0; b < B; ++b) {
    const Corners X = corners(rest_, b);
    for (int q = 0; q < 8; ++q) {
      const Eigen::Matrix3d J = mesh::trilinear::xi_jacobian(dN_dxi[un(q)], X);  // dX_i/dxi_j
      const double det = J.determinant();
      if (!std::isfinite(det) || !(det > 0)) {
        std::ostringstream msg;
        msg << brick_prefix(b) << ": det J = " << det << " at Gauss point " << q
            << " (must be > 0 and finite: the brick is inverted or degenerate, or its corners "
               "are not in the order a = sx + 2 sy + 4 sz)";
        throw InputError(msg.str());
      }
      grad_[8 * un(b) + un(q)] = dN_dxi[un(q)] * J.inverse().transpose();
      weight_[8 * un(b) + un(q)] = det;
    }
  }
  // The node-block sparsity of LinearBrickModel: column 3 n + k holds the rows 3 m + r for the
  // nodes m sharing a brick with n (sorted; an unused node keeps its diagonal block).
  std::vector<std::vector<int>> nbr(un(N));
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < 8; ++c)
      for (int a = 0; a < 8; ++a) nbr[un(bricks_(b, c))].push_back(bricks_(b, a));
  std::vector<std::int64_t> base(un(N) + 1, 0);
  for (int n = 0; n < N; ++n) {
    auto& v = nbr[un(n)];
    if (v.empty()) v.push_back(n);
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    base[un(n) + 1] = base[un(n)] + 9 * static_cast<std::int64_t>(v.size());
  }
  const std::int64_t nnz = base[un(N)];
  if (nnz > std::numeric_limits<int>::max())
    throw InputError(kWho + std::to_string(nnz) +
                     " stiffness nonzeros exceed the 32-bit index range");
  pattern_.resize(3 * N, 3 * N);
  pattern_.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  int* outer = pattern_.outerIndexPtr();
  int* inner = pattern_.innerIndexPtr();
  for (int n = 0; n < N; ++n) {
    const auto& v = nbr[un(n)];
    const int deg = static_cast<int>(v.size());
    for (int k = 0; k < 3; ++k) {
      const int start = static_cast<int>(base[un(n)]) + 3 * k * deg;
      outer[3 * n + k] = start;
      for (int m = 0; m < deg; ++m)
        for (int r = 0; r < 3; ++r) inner[start + 3 * m + r] = 3 * v[un(m)] + r;
    }
  }
  outer[3 * N] = static_cast<int>(nnz);
  std::fill(pattern_.valuePtr(), pattern_.valuePtr() + nnz, 0.0);
  slot_.resize(64 * un(B));
  stride_.resize(8 * un(B));
  for (int b = 0; b < B; ++b)
    for (int c = 0; c < 8; ++c) {
      const auto& v = nbr[un(bricks_(b, c))];
      stride_[8 * un(b) + un(c)] = 3 * static_cast<int>(v.size());
      for (int a = 0; a < 8; ++a) {
        const auto k = std::lower_bound(v.begin(), v.end(), bricks_(b, a)) - v.begin();
        slot_[64 * un(b) + 8 * un(c) + un(a)] =
            static_cast<int>(base[un(bricks_(b, c))]) + 3 * static_cast<int>(k);
      }
    }
}

void HyperelasticBrickModel::check(const Eigen::VectorXd& x) const {
  if (x.size() != rest_.size())
    throw std::invalid_argument(kWho + std::string("x has ") + std::to_string(x.size()) +
                                " entries, expected " + std::to_string(rest_.size()));
}

HyperelasticBrickModel::Corners HyperelasticBrickModel::corners(const Eigen::VectorXd& v,
                                                                int b) const {
  Corners ve;
  for (int a = 0; a < 8; ++a) ve.row(a) = v.segment<3>(3 * bricks_(b, a)).transpose();
  return ve;
}

Eigen::Matrix3d HyperelasticBrickModel::deformation_gradient(const Corners& ue, int b, int q,
                                                             bool require_positive) const {
  // F = I + Grad u, F_iJ = delta_iJ + u_ai g_aJ (= x_ai g_aJ; exactly I at rest).
  const Eigen::Matrix3d F = Eigen::Matrix3d::Identity() + ue.transpose() * grad_[8 * un(b) + un(q)];
  if (require_positive && law_ != materials::HyperelasticLaw::svk) {
    const double det = F.determinant();
    if (!(det > 0)) {
      std::ostringstream msg;
      msg << brick_prefix(b) << " inverted: det F = " << det
          << " at a Gauss point (the neo-Hookean law needs det F > 0)";
      throw SolverError(msg.str());
    }
  }
  return F;
}

double HyperelasticBrickModel::energy(const Eigen::VectorXd& x) const {
  check(x);
  double W = 0;
  for (int b = 0; b < static_cast<int>(bricks_.rows()); ++b) {
    const Corners ue = corners(x, b) - corners(rest_, b);
    for (int q = 0; q < 8; ++q)
      W += weight_[8 * un(b) + un(q)] *
           materials::strain_energy_density(law_, lame_, deformation_gradient(ue, b, q, false));
  }
  return W;  // neo_hookean: +inf once a Gauss point has det F <= 0
}

Eigen::VectorXd HyperelasticBrickModel::energy_gradient(const Eigen::VectorXd& x) const {
  check(x);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(rest_.size());
  for (int b = 0; b < static_cast<int>(bricks_.rows()); ++b) {
    const Corners ue = corners(x, b) - corners(rest_, b);
    Eigen::Matrix<double, 8, 3> fe = Eigen::Matrix<double, 8, 3>::Zero();
    for (int q = 0; q < 8; ++q) {
      const Eigen::Matrix3d P =
          materials::first_piola(law_, lame_, deformation_gradient(ue, b, q, true));
      fe.noalias() += weight_[8 * un(b) + un(q)] * grad_[8 * un(b) + un(q)] * P.transpose();
    }
    for (int a = 0; a < 8; ++a) g.segment<3>(3 * bricks_(b, a)) += fe.row(a).transpose();
  }
  return g;
}

void HyperelasticBrickModel::assemble(const Eigen::VectorXd& x, double* values) const {
  ElementMatrix Ke;
  Eigen::Matrix<double, 9, 24, Eigen::RowMajor> T;
  for (int b = 0; b < static_cast<int>(bricks_.rows()); ++b) {
    const Corners ue = corners(x, b) - corners(rest_, b);
    Ke.setZero();
    for (int q = 0; q < 8; ++q) {
      const Grad8& g = grad_[8 * un(b) + un(q)];
      const materials::Tangent A =
          weight_[8 * un(b) + un(q)] *
          materials::first_piola_tangent(law_, lame_, deformation_gradient(ue, b, q, true));
      // T(3 i + J, 3 c + k) = sum_L A_iJkL g_cL, then Ke(3 a + i, .) += sum_J g_aJ T(3 i + J, .).
      for (int c = 0; c < 8; ++c)
        for (int k = 0; k < 3; ++k)
          T.col(3 * c + k).noalias() = A.middleCols<3>(3 * k) * g.row(c).transpose();
      for (int a = 0; a < 8; ++a)
        for (int i = 0; i < 3; ++i)
          Ke.row(3 * a + i).noalias() += g.row(a) * T.middleRows<3>(3 * i);
    }
    const ElementMatrix Ks = 0.5 * (Ke + Ke.transpose());  // exactly symmetric K
    for (int c = 0; c < 8; ++c) {
      const int stride = stride_[8 * un(b) + un(c)];
      for (int a = 0; a < 8; ++a) {
        double* v = values + slot_[64 * un(b) + 8 * un(c) + un(a)];
        for (int k = 0; k < 3; ++k)
          for (int r = 0; r < 3; ++r) v[k * stride + r] += Ks(3 * a + r, 3 * c + k);
      }
    }
  }
}

mss::SparseMatrix HyperelasticBrickModel::tangent(const Eigen::VectorXd& x) const {
  check(x);
  mss::SparseMatrix K = pattern_;
  assemble(x, K.valuePtr());
  return K;
}

void HyperelasticBrickModel::tangent_into(const Eigen::VectorXd& x, mss::SparseMatrix& K) const {
  check(x);
  const Eigen::Index nnz = pattern_.nonZeros();
  if (K.rows() == pattern_.rows() && K.cols() == pattern_.cols() && K.isCompressed() &&
      K.nonZeros() == nnz) {
    std::copy(pattern_.innerIndexPtr(), pattern_.innerIndexPtr() + nnz, K.innerIndexPtr());
    std::copy(pattern_.outerIndexPtr(), pattern_.outerIndexPtr() + pattern_.outerSize() + 1,
              K.outerIndexPtr());
    std::fill(K.valuePtr(), K.valuePtr() + nnz, 0.0);
  } else {
    K = pattern_;
  }
  assemble(x, K.valuePtr());
}

std::unique_ptr<mss::ForceModel> make_hyperelastic_brick_model(const mesh::HexMesh& mesh,
                                                               const mesh::Material& material,
                                                               materials::HyperelasticLaw law) {
  return std::make_unique<HyperelasticBrickModel>(mesh, material, law);
}

ModelEntry fem_q1_svk() {
  ModelEntry e;
  e.name = "fem-q1-svk";
  e.description = "Q1 total-Lagrangian St. Venant-Kirchhoff brick (finite strain; 2x2x2 Gauss)";
  e.geometrically_nonlinear = true;
  e.passes_patch_test = true;
  e.masses = {MassKind::lumped, MassKind::consistent};  // trilinear displacements: Q1 mass
  e.make = [](const mesh::Problem& p, const ModelSettings&) {
    return make_hyperelastic_brick_model(p.mesh, p.material, materials::HyperelasticLaw::svk);
  };
  return e;
}

}  // namespace mssfem::models
