// The corrective laws of model.md section 4 (step 3 and its derivative) and the table that names
// them. A new law is one class below and one row of kRules (plus its CorrectiveRule value).
#include "mssfem/mss/forces/corrective_laws.hpp"

#include <iterator>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/corrective.hpp"

namespace mssfem::mss {
namespace {

/// `deformation` (model.md section 4 step 3): sigma_i = lambda (J - 1) + 2 mu eps_i,
/// F_i = sigma_i A_i; dF_i/dg_m = A_i (lambda dJ/dg_m + delta_im 2 mu d_m / L_m).
class DeformationLaw final : public CorrectiveLaw {
 public:
  void face_forces(const CorrectiveSet& s, int e, const BrickKinematics& k, double /*scale*/,
                   Eigen::Vector3d& F, FaceForceJacobian* dF) const override {
    const int dim = s.dim;
    const Eigen::Vector3d L = s.sizes.row(e).transpose();
    for (int i = 0; i < dim; ++i) {
      F(i) = k.area(i) * (s.lambda * (k.J - 1) + 2 * s.mu * k.eps(i));
      if (dF)
        for (int m = 0; m < dim; ++m) {
          Eigen::Vector3d r = s.lambda * k.dJ.col(m);
          if (m == i) r += 2 * s.mu * k.d.col(m) / L(m);
          dF->block<1, 3>(i, 3 * m) = k.area(i) * r.transpose();
        }
    }
  }
};

/// `trace` (model.md section 4, variant): sigma_i = lambda sum_m eps_m + 2 mu eps_i;
/// dF_i/dg_m = A_i (lambda + delta_im 2 mu) d_m / L_m.
class TraceLaw final : public CorrectiveLaw {
 public:
  void face_forces(const CorrectiveSet& s, int e, const BrickKinematics& k, double /*scale*/,
                   Eigen::Vector3d& F, FaceForceJacobian* dF) const override {
    const int dim = s.dim;
    const Eigen::Vector3d L = s.sizes.row(e).transpose();
    for (int i = 0; i < dim; ++i) {
      F(i) = k.area(i) * (s.lambda * k.eps.head(dim).sum() + 2 * s.mu * k.eps(i));
      if (dF)
        for (int m = 0; m < dim; ++m) {
          const double coef = s.lambda + (m == i ? 2 * s.mu : 0.0);
          dF->block<1, 3>(i, 3 * m) = k.area(i) * coef * k.d.col(m).transpose() / L(m);
        }
    }
  }
  bool symmetric_tangent() const override { return true; }
};

/// `applied` (model.md section 4, variant): F_i is the given per-element load (set.applied)
/// times the load scale, independent of the positions (dF = 0).
class AppliedLaw final : public CorrectiveLaw {
 public:
  void face_forces(const CorrectiveSet& s, int e, const BrickKinematics& /*k*/, double load_scale,
                   Eigen::Vector3d& F, FaceForceJacobian* /*dF*/) const override {
    for (int i = 0; i < s.dim; ++i) F(i) = load_scale * s.applied(e, i);
  }
};

/// `none`: no corrective forces (F_i = 0).
class NoLaw final : public CorrectiveLaw {
 public:
  void face_forces(const CorrectiveSet&, int, const BrickKinematics&, double, Eigen::Vector3d&,
                   FaceForceJacobian*) const override {}
  bool acts() const override { return false; }
};

const DeformationLaw kDeformation{};
const TraceLaw kTrace{};
const AppliedLaw kApplied{};
const NoLaw kNone{};

}  // namespace

const CorrectiveLaw& corrective_law(CorrectiveRule rule) {
  switch (rule) {
    case CorrectiveRule::deformation:
      return kDeformation;
    case CorrectiveRule::trace:
      return kTrace;
    case CorrectiveRule::applied:
      return kApplied;
    case CorrectiveRule::none:
      return kNone;
  }
  throw InputError("corrective rule " + std::to_string(static_cast<int>(rule)) + " has no law");
}

}  // namespace mssfem::mss
