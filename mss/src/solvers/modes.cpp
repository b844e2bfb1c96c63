// Zero-energy mode counting by dense SVD of the reduced tangent (model.md section 5).
#include "mssfem/mss/solvers/modes.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

std::vector<int> with_planar_dofs(const ForceModel& model, std::vector<int> fixed) {
  if (model.planar())
    for (int i = 0; i < model.num_nodes(); ++i) fixed.push_back(3 * i + 2);
  std::sort(fixed.begin(), fixed.end());
  fixed.erase(std::unique(fixed.begin(), fixed.end()), fixed.end());
  return fixed;
}

Eigen::MatrixXd rigid_modes(const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size() / 3;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < n; ++i) c += x.segment<3>(3 * i);
  if (n > 0) c /= static_cast<double>(n);
  Eigen::MatrixXd R = Eigen::MatrixXd::Zero(3 * n, 6);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d r = x.segment<3>(3 * i) - c;
    for (int a = 0; a < 3; ++a) {
      R(3 * i + a, a) = 1;
      R.block<3, 1>(3 * i, 3 + a) = Eigen::Vector3d::Unit(a).cross(r);
    }
  }
  return R;
}

ZeroModeReport count_zero_energy_modes(const ForceModel& model, std::vector<int> fixed_dofs,
                                       const Eigen::VectorXd* x, double rel_tol,
                                       int max_dense_dofs) {
  fixed_dofs = with_planar_dofs(model, std::move(fixed_dofs));
  const int n = model.num_dofs();
  std::vector<int> free_index(static_cast<size_t>(n), 0);
  for (int d : fixed_dofs) free_index[static_cast<size_t>(d)] = -1;
  int nf = 0;
  for (auto& v : free_index)
    if (v == 0) v = nf++;
  ZeroModeReport rep;
  rep.free_dofs = nf;
  if (nf > max_dense_dofs) {
    throw InputError(
        "count_zero_energy_modes: " + std::to_string(nf) +
        " free DOFs exceed the dense limit max_dense_dofs = " + std::to_string(max_dense_dofs));
  }
  const Eigen::VectorXd& xr = x ? *x : model.rest_positions();
  const SparseMatrix K = model.tangent(xr);
  Eigen::MatrixXd Kf = Eigen::MatrixXd::Zero(nf, nf);
  for (int c = 0; c < K.outerSize(); ++c)
    for (SparseMatrix::InnerIterator it(K, c); it; ++it) {
      const int r = free_index[static_cast<size_t>(it.row())];
      const int cc = free_index[static_cast<size_t>(it.col())];
      if (r >= 0 && cc >= 0) Kf(r, cc) = it.value();
    }
  if (nf > 0) {
    // Singular values first (about 5x cheaper than with vectors); vectors only when singular.
    Eigen::BDCSVD<Eigen::MatrixXd> values(Kf);
    const Eigen::VectorXd& s = values.singularValues();
    rep.sigma_max = s(0);
    int rank = 0;
    for (Eigen::Index i = 0; i < s.size(); ++i)
      if (s(i) > rel_tol * rep.sigma_max) ++rank;
    rep.nullity = nf - rank;
    if (rep.nullity > 0) {
      Eigen::BDCSVD<Eigen::MatrixXd> svd(Kf, Eigen::ComputeFullU | Eigen::ComputeFullV);
      rep.right_null = svd.matrixV().rightCols(rep.nullity);
      rep.left_null = svd.matrixU().rightCols(rep.nullity);
    } else {
      rep.right_null.resize(nf, 0);
      rep.left_null.resize(nf, 0);
    }
  }
  // Rigid motions that vanish on every fixed DOF: 6 - rank of their fixed rows.
  const Eigen::MatrixXd R = rigid_modes(model.rest_positions());
  Eigen::MatrixXd Rf(static_cast<Eigen::Index>(fixed_dofs.size()), 6);
  for (size_t i = 0; i < fixed_dofs.size(); ++i)
    Rf.row(static_cast<Eigen::Index>(i)) = R.row(fixed_dofs[i]);
  int rank_fixed = 0;
  if (Rf.rows() > 0) {
    Eigen::JacobiSVD<Eigen::MatrixXd> sv(Rf);
    const Eigen::VectorXd& s = sv.singularValues();
    for (Eigen::Index i = 0; i < s.size(); ++i)
      if (s(i) > 1e-9 * std::max(1.0, s(0))) ++rank_fixed;
  }
  rep.rigid_modes = 6 - rank_fixed;
  rep.zero_energy_modes = std::max(0, rep.nullity - rep.rigid_modes);
  return rep;
}

}  // namespace mssfem::mss
