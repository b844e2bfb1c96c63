#pragma once
// The linear (infinitesimal) response of any force model about its rest configuration, as a
// ForceModel: K0 = the symmetric part of the rest tangent, frozen. Studies that compare the
// discretisations of linear elasticity (modes, transient response) run every model through it,
// so that geometric nonlinearity does not enter the comparison.
//
// Sign convention (force_model.hpp): forces(x) = -K0 (x - X), energy(x) = 1/2 u^T K0 u with
// u = x - X, tangent = energy_hessian = K0, energy_gradient = K0 u.
#include <memory>

#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

class LinearizedModel final : public ForceModel {
 public:
  /// Copies the model's rest positions and masses and (K + K^T)/2 of its rest tangent.
  explicit LinearizedModel(const ForceModel& model);

  int num_nodes() const override { return static_cast<int>(masses_.size()); }
  const Eigen::VectorXd& rest_positions() const override { return rest_; }
  const Eigen::VectorXd& masses() const override { return masses_; }
  double energy(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override;
  SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override;
  SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override { return tangent(x); }
  bool symmetric_tangent() const override { return true; }
  bool planar() const override { return planar_; }
  /// |K - K^T|_F / |K|_F of the model's rest tangent (0 when symmetric).
  double antisymmetry() const { return antisymmetry_; }

 private:
  Eigen::VectorXd displacement(const Eigen::VectorXd& x) const;  ///< x - X, size checked
  Eigen::VectorXd rest_, masses_;
  SparseMatrix K0_;
  bool planar_ = false;
  double antisymmetry_ = 0;
};

}  // namespace mssfem::mss
