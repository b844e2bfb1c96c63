// ExplicitStepper: structure-of-arrays state on a box lattice, flat 3N state otherwise.
#include "mssfem/mss/lattice/explicit_stepper.hpp"

#include <cmath>
#include <string>

#include "lattice/lattice_soa.hpp"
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

namespace {
void check_dt(double dt) {
  if (!(dt > 0) || !std::isfinite(dt))
    throw InputError("ExplicitStepper::step: dt = " + std::to_string(dt) + " must be > 0");
}
}  // namespace

void ExplicitStepper::flat_step(double dt, Eigen::VectorXd* f, double* W) {
  if (!f && alpha_ == 0) {
    model_.symplectic_euler_step(x_, v_, dt, minv_, f_ext_);
    return;
  }
  Eigen::VectorXd fx = model_.forces(x_);
  if (W) *W = model_.energy(x_);
  v_ += dt * (minv_.cwiseProduct(fx + f_ext_) - alpha_ * v_);
  x_ += dt * v_;
  if (f) f->swap(fx);
}

void ExplicitStepper::lattice_step(double dt, bool report) {
  const Eigen::Index len = soa_->len;
  double* b = buf_.data();
  SoAState st;
  for (int r = 0; r < 3; ++r) {
    st.x[r] = b + r * len;
    st.v[r] = b + (3 + r) * len;
    st.minv[r] = b + (6 + r) * len;
    st.f_ext[r] = b + (9 + r) * len;
  }
  st.alpha = alpha_;
  if (report) {
    if (force_.size() != 3 * len) force_ = Eigen::VectorXd::Zero(3 * len);
    if (energy_.size() != len) energy_ = Eigen::VectorXd::Zero(len);
    for (int r = 0; r < 3; ++r) st.force[r] = force_.data() + r * len;
    st.force_chunks = force_chunks_.data();
    st.energy = energy_.data();
  }
  lattice_soa_symplectic_euler(*soa_, st, dt);
}

void ExplicitStepper::step(double dt, int steps) {
  check_dt(dt);
  for (int s = 0; s < steps; ++s) {
    if (soa_)
      lattice_step(dt, false);
    else
      flat_step(dt, nullptr, nullptr);
  }
}

void ExplicitStepper::step_reporting(double dt, const std::vector<int>& dofs, Eigen::VectorXd& f,
                                     double& W) {
  check_dt(dt);
  for (const int d : dofs)
    if (d < 0 || d >= model_.num_dofs())
      throw InputError("ExplicitStepper::step_reporting: DOF " + std::to_string(d) +
                       " out of range");
  f.resize(static_cast<Eigen::Index>(dofs.size()));
  if (!soa_) {
    Eigen::VectorXd fx;
    flat_step(dt, &fx, &W);
    for (size_t i = 0; i < dofs.size(); ++i) f(static_cast<Eigen::Index>(i)) = fx(dofs[i]);
    return;
  }
  if (dofs != report_dofs_ || force_chunks_.empty()) {
    report_dofs_ = dofs;
    force_chunks_.assign(static_cast<size_t>(soa_->len / 8), 0);
    for (const int d : dofs)
      force_chunks_[static_cast<size_t>(soa_->point[static_cast<size_t>(d / 3)] / 8)] = 1;
  }
  lattice_step(dt, true);
  const Eigen::Index len = soa_->len;
  for (size_t i = 0; i < dofs.size(); ++i)
    f(static_cast<Eigen::Index>(i)) =
        force_((dofs[i] % 3) * len + soa_->point[static_cast<size_t>(dofs[i] / 3)]);
  // W in one order for any thread count: per block of the sweep's thread ranges, then over the
  // blocks. Each thread sums about the blocks its sweep wrote (a serial pass would pull the other
  // threads' lines into this core and slow their next sweep 1.6x: examples/lion.prm).
  constexpr int B = kLatticeBlock;
  const int nb = (soa_->n + B - 1) / B;
  energy_blocks_.resize(nb);
#pragma omp parallel for schedule(static) if (nb >= 16)
  for (int bk = 0; bk < nb; ++bk) {
    double s = 0;
    for (int p = B * bk; p < std::min(soa_->n, B * bk + B); ++p) s += energy_(p);
    energy_blocks_(bk) = s;
  }
  W = 0;
  for (int bk = 0; bk < nb; ++bk) W += energy_blocks_(bk);
}

void ExplicitStepper::set_damping(double alpha) {
  if (!(alpha >= 0) || !std::isfinite(alpha))
    throw InputError("ExplicitStepper: damping alpha = " + std::to_string(alpha) +
                     " must be finite and >= 0");
  alpha_ = alpha;
}

void ExplicitStepper::set_external_forces(const Eigen::VectorXd& f_ext) {
  const Eigen::Index m = model_.num_dofs();
  if (f_ext.size() != m || !f_ext.allFinite())
    throw InputError("ExplicitStepper: f_ext must have 3N = " + std::to_string(m) +
                     " finite entries");
  if (!soa_) {
    f_ext_ = f_ext;
    return;
  }
  for (Eigen::Index i = 0; i < model_.num_nodes(); ++i) {
    const Eigen::Index p = soa_->point[static_cast<size_t>(i)];
    for (int r = 0; r < 3; ++r) buf_((9 + r) * soa_->len + p) = f_ext(3 * i + r);
  }
}

void ExplicitStepper::set_dofs(const std::vector<int>& dofs, const Eigen::VectorXd& x,
                               const Eigen::VectorXd& v) {
  const auto n = static_cast<Eigen::Index>(dofs.size());
  if (x.size() != n || v.size() != n)
    throw InputError("ExplicitStepper::set_dofs: one x and one v per DOF");
  for (Eigen::Index i = 0; i < n; ++i) {
    const int d = dofs[static_cast<size_t>(i)];
    if (d < 0 || d >= model_.num_dofs())
      throw InputError("ExplicitStepper::set_dofs: DOF " + std::to_string(d) + " out of range");
    if (!soa_) {
      x_(d) = x(i);
      v_(d) = v(i);
      continue;
    }
    const Eigen::Index p = soa_->point[static_cast<size_t>(d / 3)];
    buf_((d % 3) * soa_->len + p) = x(i);
    buf_((3 + d % 3) * soa_->len + p) = v(i);
  }
}

void ExplicitStepper::gather(int first, Eigen::VectorXd& out) const {
  const Eigen::Index nn = model_.num_nodes(), len = soa_->len;
  out.resize(3 * nn);
  const double* b = buf_.data() + first * len;
  // On all threads, each reading about the points its sweep wrote (nodes are numbered in
  // lattice order on voxel meshes and box grids).
#pragma omp parallel for schedule(static) if (nn >= 4096)
  for (Eigen::Index i = 0; i < nn; ++i) {
    const Eigen::Index p = soa_->point[static_cast<size_t>(i)];
    for (int r = 0; r < 3; ++r) out(3 * i + r) = b[r * len + p];
  }
}

Eigen::VectorXd ExplicitStepper::positions() const {
  if (!soa_) return x_;
  Eigen::VectorXd x;
  gather(0, x);
  return x;
}

Eigen::VectorXd ExplicitStepper::velocities() const {
  if (!soa_) return v_;
  Eigen::VectorXd v;
  gather(3, v);
  return v;
}

void ExplicitStepper::state(Eigen::VectorXd& x, Eigen::VectorXd& v) const {
  if (!soa_) {
    x = x_;
    v = v_;
    return;
  }
  gather(0, x);
  gather(3, v);
}

double ExplicitStepper::step_bytes() const {
  return soa_ ? lattice_soa_step_bytes(*soa_) : model_.fused_step_bytes();
}

}  // namespace mssfem::mss
