// The linearised force model (linearized.hpp).
#include "mssfem/mss/forces/linearized.hpp"

#include <string>

#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

LinearizedModel::LinearizedModel(const ForceModel& model)
    : rest_(model.rest_positions()), masses_(model.masses()), planar_(model.planar()) {
  const SparseMatrix K = model.tangent(rest_);
  const SparseMatrix Kt = K.transpose();
  const double norm = K.norm();
  antisymmetry_ = norm > 0 ? (K - Kt).norm() / norm : 0;
  K0_ = 0.5 * (K + Kt);
  K0_.makeCompressed();
}

Eigen::VectorXd LinearizedModel::displacement(const Eigen::VectorXd& x) const {
  if (x.size() != rest_.size())
    throw InputError("LinearizedModel: position vector has " + std::to_string(x.size()) +
                     " entries, expected " + std::to_string(rest_.size()));
  return x - rest_;
}

double LinearizedModel::energy(const Eigen::VectorXd& x) const {
  const Eigen::VectorXd u = displacement(x);
  return 0.5 * u.dot(K0_ * u);
}

Eigen::VectorXd LinearizedModel::forces(const Eigen::VectorXd& x) const {
  return -(K0_ * displacement(x));
}

SparseMatrix LinearizedModel::tangent(const Eigen::VectorXd& x) const {
  displacement(x);
  return K0_;
}

Eigen::VectorXd LinearizedModel::energy_gradient(const Eigen::VectorXd& x) const {
  return K0_ * displacement(x);
}

}  // namespace mssfem::mss
