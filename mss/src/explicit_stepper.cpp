// ExplicitStepper: structure-of-arrays state on a box lattice, flat 3N state otherwise.
#include "mssfem/mss/explicit_stepper.hpp"

#include <cmath>
#include <string>

#include "lattice_soa.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::mss {

ExplicitStepper::ExplicitStepper(const MassSpringModel& model, const Eigen::VectorXd& x,
                                 const Eigen::VectorXd& v, const Eigen::VectorXd& minv,
                                 const Eigen::VectorXd& f_ext)
    : model_(model) {
  const Eigen::Index m = model.num_dofs();
  if (x.size() != m || v.size() != m || minv.size() != m || f_ext.size() != m)
    throw InputError("ExplicitStepper: x, v, minv and f_ext must have 3N = " + std::to_string(m) +
                     " entries");
  if (!x.allFinite() || !v.allFinite() || !f_ext.allFinite())
    throw InputError("ExplicitStepper: x, v and f_ext must be finite");
  for (Eigen::Index d = 0; d < m; ++d)
    if (!(minv(d) >= 0 && std::isfinite(minv(d))))
      throw InputError("ExplicitStepper: minv(" + std::to_string(d) +
                       ") = " + std::to_string(minv(d)) + " must be finite and >= 0");
  const CorrectiveSet* cs = model.corrective() ? &*model.corrective() : nullptr;
  soa_ = lattice_soa(model.rest_, model.springs_, cs, model.load_scale_);
  if (soa_ && cs && corrective_law(cs->rule).acts() && !soa_->bricks) soa_.reset();
  if (!soa_) {
    x_ = x;
    v_ = v;
    minv_ = minv;
    f_ext_ = f_ext;
    return;
  }
  const Eigen::Index len = soa_->len;
  buf_ = Eigen::VectorXd::Zero(12 * len);  // holes and padding stay zero
  const Eigen::VectorXd* src[4] = {&x, &v, &minv, &f_ext};
  const Eigen::Index nn = model.num_nodes();
  for (int q = 0; q < 4; ++q)
    for (int r = 0; r < 3; ++r)
      for (Eigen::Index i = 0; i < nn; ++i)
        buf_((3 * q + r) * len + soa_->point[static_cast<size_t>(i)]) = (*src[q])(3 * i + r);
}

ExplicitStepper::~ExplicitStepper() = default;

void ExplicitStepper::step(double dt, int steps) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError("ExplicitStepper::step: dt = " + std::to_string(dt) + " must be > 0");
  if (!soa_) {
    for (int s = 0; s < steps; ++s) model_.symplectic_euler_step(x_, v_, dt, minv_, f_ext_);
    return;
  }
  const Eigen::Index len = soa_->len;
  double* b = buf_.data();
  SoAState st;
  for (int r = 0; r < 3; ++r) {
    st.x[r] = b + r * len;
    st.v[r] = b + (3 + r) * len;
    st.minv[r] = b + (6 + r) * len;
    st.f_ext[r] = b + (9 + r) * len;
  }
  for (int s = 0; s < steps; ++s) lattice_soa_symplectic_euler(*soa_, st, dt);
}

Eigen::VectorXd ExplicitStepper::gather(int first) const {
  const Eigen::Index nn = model_.num_nodes();
  Eigen::VectorXd out(3 * nn);
  for (int r = 0; r < 3; ++r)
    for (Eigen::Index i = 0; i < nn; ++i)
      out(3 * i + r) = buf_((first + r) * soa_->len + soa_->point[static_cast<size_t>(i)]);
  return out;
}

Eigen::VectorXd ExplicitStepper::positions() const {
  return soa_ ? gather(0) : x_;
}

Eigen::VectorXd ExplicitStepper::velocities() const {
  return soa_ ? gather(3) : v_;
}

double ExplicitStepper::step_bytes() const {
  return soa_ ? lattice_soa_step_bytes(*soa_) : model_.fused_step_bytes();
}

}  // namespace mssfem::mss
