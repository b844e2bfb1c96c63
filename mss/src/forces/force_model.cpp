// Forces and energy of the mass-spring models (the tangent is assembled in
// tangent_assembly.cpp); deterministic OpenMP loops, no atomics on doubles: spring shares are
// summed per node in a fixed order, corrective elements are scattered by a fixed schedule.
#include "mssfem/mss/forces/force_model.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <mutex>
#include <string>

#include "lattice/lattice_springs.hpp"
#include "mssfem/mesh/error.hpp"
#include "forces/tangent_pattern.hpp"

namespace mssfem::mss {

// Loops shorter than this run serially: forking threads costs more than the work (and spinning
// OpenMP threads on a loaded machine cost far more).
constexpr int kMinParallel = 4096;
// A corrective element costs about 130 ns: a schedule phase of this many is worth forking for.
constexpr int kMinParallelElements = 256;

Eigen::VectorXd flatten(const Eigen::MatrixX3d& m) {
  Eigen::VectorXd v(3 * m.rows());
  for (Eigen::Index i = 0; i < m.rows(); ++i) v.segment<3>(3 * i) = m.row(i).transpose();
  return v;
}

Eigen::MatrixX3d unflatten(const Eigen::VectorXd& v) {
  Eigen::MatrixX3d m(v.size() / 3, 3);
  for (Eigen::Index i = 0; i < m.rows(); ++i) m.row(i) = v.segment<3>(3 * i).transpose();
  return m;
}

MassSpringModel::MassSpringModel(Eigen::MatrixX3d rest_nodes, SpringSet springs,
                                 Eigen::VectorXd masses, std::optional<CorrectiveSet> corrective,
                                 bool planar)
    : rest_(flatten(rest_nodes)),
      masses_(std::move(masses)),
      springs_(std::move(springs)),
      corrective_(std::move(corrective)),
      planar_(planar) {
  const int n = static_cast<int>(rest_nodes.rows());
  if (masses_.size() != n) throw InputError("MassSpringModel: masses size != number of nodes");
  if (corrective_ && !corrective_law(corrective_->rule).acts()) corrective_.reset();
  // springs by lower node
  up_ptr_.assign(static_cast<size_t>(n) + 1, 0);
  for (int s = 0; s < springs_.num_springs(); ++s) {
    const int p = springs_.nodes(s, 0), q = springs_.nodes(s, 1);
    if (p < 0 || p >= n || q < 0 || q >= n)
      throw InputError("MassSpringModel: spring node out of range");
    if (p == q) throw InputError("MassSpringModel: spring " + std::to_string(s) + " has p == q");
    ++up_ptr_[static_cast<size_t>(std::min(p, q)) + 1];
    up_span_ = std::max(up_span_, std::abs(q - p));
  }
  for (int i = 0; i < n; ++i) up_ptr_[i + 1] += up_ptr_[i];
  {
    const size_t S = static_cast<size_t>(springs_.num_springs());
    up_q_.resize(S);
    up_k_.resize(S);
    up_L0_.resize(S);
    std::vector<int> fill(up_ptr_.begin(), up_ptr_.end() - 1);
    for (int s = 0; s < springs_.num_springs(); ++s) {
      const int p = springs_.nodes(s, 0), q = springs_.nodes(s, 1);
      const size_t t = static_cast<size_t>(fill[static_cast<size_t>(std::min(p, q))]++);
      up_q_[t] = std::max(p, q);
      up_k_[t] = springs_.k(s);
      up_L0_[t] = springs_.rest_length(s);
    }
  }
  if (corrective_)
    corrective_schedule_ = std::make_unique<ScatterSchedule>(
        scatter::schedule_items(n, corrective_->num_elements(), corrective_->num_corners(),
                                [this](int e, int a) { return corrective_->corners(e, a); }));
}

void MassSpringModel::check(const Eigen::VectorXd& x) const {
  if (x.size() != rest_.size()) {
    throw InputError("MassSpringModel: position vector has " + std::to_string(x.size()) +
                     " entries, expected " + std::to_string(rest_.size()));
  }
}

bool MassSpringModel::symmetric_tangent() const {
  return !corrective_ || corrective_law(corrective_->rule).symmetric_tangent();
}

double MassSpringModel::energy(const Eigen::VectorXd& x) const {
  check(x);
  const int S = springs_.num_springs();
  double W = 0;
  // A fixed-schedule reduction over a fixed thread count is not bitwise reproducible across
  // thread counts; the sum is done sequentially over per-spring terms computed in parallel.
  Eigen::VectorXd w(S);
#pragma omp parallel for schedule(static) if (S > kMinParallel)
  for (int s = 0; s < S; ++s) {
    const double l =
        (x.segment<3>(3 * springs_.nodes(s, 1)) - x.segment<3>(3 * springs_.nodes(s, 0))).norm();
    const double dl = l - springs_.rest_length(s);
    w(s) = 0.5 * springs_.k(s) * dl * dl;  // model.md section 1
  }
  for (int s = 0; s < S; ++s) W += w(s);
  return W;
}

namespace {

// Spring kernel of the sweep, vectorised over a block of springs: c = k (l - L0) / l and
// d = x_q - x_p (SoA scratch). Compiled for AVX2+FMA and generic x86-64, chosen at run time.
// The force on q is -c d, on p +c d (model.md section 1).
__attribute__((always_inline)) inline void spring_block_body(
    int m, const int* __restrict P, const int* __restrict Q, const double* __restrict K,
    const double* __restrict L0, const double* __restrict x, double* __restrict c,
    double* __restrict dx, double* __restrict dy, double* __restrict dz) {
#pragma omp simd
  for (int i = 0; i < m; ++i) {
    const double* xp = x + 3 * static_cast<long long>(P[i]);
    const double* xq = x + 3 * static_cast<long long>(Q[i]);
    const double ex = xq[0] - xp[0], ey = xq[1] - xp[1], ez = xq[2] - xp[2];
    const double l = std::sqrt(ex * ex + ey * ey + ez * ez);
    c[i] = l > 0 ? K[i] * (l - L0[i]) / l : 0.0;
    dx[i] = ex;
    dy[i] = ey;
    dz[i] = ez;
  }
}

__attribute__((target("avx2,fma"))) void spring_block_avx2(int m, const int* P, const int* Q,
                                                           const double* K, const double* L0,
                                                           const double* x, double* c, double* dx,
                                                           double* dy, double* dz) {
  spring_block_body(m, P, Q, K, L0, x, c, dx, dy, dz);
}

void spring_block_generic(int m, const int* P, const int* Q, const double* K, const double* L0,
                          const double* x, double* c, double* dx, double* dy, double* dz) {
  spring_block_body(m, P, Q, K, L0, x, c, dx, dy, dz);
}

using SpringBlockFn = void (*)(int, const int*, const int*, const double*, const double*,
                               const double*, double*, double*, double*, double*);

SpringBlockFn spring_block() {
  static const SpringBlockFn fn = [] {
    __builtin_cpu_init();
    const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    const char* env = std::getenv("MSSFEM_NO_AVX2");
    return (avx2 && !(env && *env == '1')) ? &spring_block_avx2 : &spring_block_generic;
  }();
  return fn;
}

constexpr int kBlockNodes = 64;      // nodes per vectorised block
constexpr int kBlockSprings = 2048;  // scratch capacity; larger blocks are split by node

}  // namespace

template <class Sink>
void MassSpringModel::spring_sweep(const double* x, double* xw, Sink&& sink) const {
  const int n = num_nodes();
  const int S = static_cast<int>(up_q_.size());
  int ring = 1;
  while (ring < up_span_ + 1) ring <<= 1;
  ring = std::min(ring, std::max(1, n));
  const bool pow2 = (ring & (ring - 1)) == 0;
  const int mask = ring - 1;
  const SpringBlockFn kernel = spring_block();
  const int threads = S > kMinParallel ? omp_get_max_threads() : 1;
#pragma omp parallel num_threads(threads)
  {
    const int nt = omp_get_num_threads(), t = omp_get_thread_num();
    // Node range [a, b) holding about S / nt springs.
    const auto split = [&](int k) {
      if (k <= 0) return 0;
      if (k >= nt) return n;
      const long long target = static_cast<long long>(S) * k / nt;
      return static_cast<int>(std::lower_bound(up_ptr_.begin(), up_ptr_.end(), target) -
                              up_ptr_.begin());
    };
    const int a = std::min(split(t), n), b = std::min(split(t + 1), n);
    // In-place updates (xw): the positions of the first up_span_ nodes of the range are still
    // read by lower threads' springs, so they are written after the last barrier.
    const int defer_end = xw ? std::min(b, a + up_span_) : a;
    std::vector<double> defer(3 * static_cast<size_t>(std::max(0, defer_end - a)));
    std::vector<double> acc(3 * static_cast<size_t>(ring), 0.0);
    const auto slot = [&](int i) {
      return 3 * static_cast<size_t>(pow2 ? (i & mask) : (i % ring));
    };
    std::vector<int> P(kBlockSprings);
    std::vector<double> c(kBlockSprings), dx(kBlockSprings), dy(kBlockSprings), dz(kBlockSprings);
    // Process springs of lower nodes [p0, p1) (at most kBlockSprings of them); contributions to
    // the lower node go to acc only when `own`, to upper nodes only when they lie in [lo, b).
    const auto block = [&](int p0, int p1, int lo, bool own) {
      const int s0 = up_ptr_[static_cast<size_t>(p0)], s1 = up_ptr_[static_cast<size_t>(p1)];
      for (int p = p0; p < p1; ++p)
        for (int s = up_ptr_[static_cast<size_t>(p)]; s < up_ptr_[static_cast<size_t>(p) + 1]; ++s)
          P[static_cast<size_t>(s - s0)] = p;
      kernel(s1 - s0, P.data(), up_q_.data() + s0, up_k_.data() + s0, up_L0_.data() + s0, x,
             c.data(), dx.data(), dy.data(), dz.data());
      for (int p = p0; p < p1; ++p) {
        const size_t sp = slot(p);
        double ax = acc[sp], ay = acc[sp + 1], az = acc[sp + 2];
        for (int s = up_ptr_[static_cast<size_t>(p)]; s < up_ptr_[static_cast<size_t>(p) + 1];
             ++s) {
          const size_t j = static_cast<size_t>(s - s0);
          const double fx = c[j] * dx[j], fy = c[j] * dy[j], fz = c[j] * dz[j];
          ax += fx;
          ay += fy;
          az += fz;
          const int q = up_q_[static_cast<size_t>(s)];
          if (q >= lo && q < b) {
            const size_t sq = slot(q);
            acc[sq] -= fx;
            acc[sq + 1] -= fy;
            acc[sq + 2] -= fz;
          }
        }
        if (own) {
          double* xo = xw ? (p < defer_end ? &defer[3 * static_cast<size_t>(p - a)]
                                           : xw + 3 * static_cast<size_t>(p))
                          : nullptr;
          sink(p, ax, ay, az, xo);
          acc[sp] = acc[sp + 1] = acc[sp + 2] = 0;
        }
      }
    };
    const auto sweep = [&](int from, int to, int lo, bool own) {
      for (int p0 = from; p0 < to;) {
        int p1 = std::min(to, p0 + kBlockNodes);
        while (p1 > p0 + 1 &&
               up_ptr_[static_cast<size_t>(p1)] - up_ptr_[static_cast<size_t>(p0)] > kBlockSprings)
          p1 = p0 + (p1 - p0) / 2;
        if (up_ptr_[static_cast<size_t>(p1)] - up_ptr_[static_cast<size_t>(p0)] > kBlockSprings) {
          // one node with more springs than the scratch holds: grow the scratch
          const size_t need = static_cast<size_t>(up_ptr_[static_cast<size_t>(p1)] -
                                                  up_ptr_[static_cast<size_t>(p0)]);
          if (P.size() < need) {
            P.resize(need);
            c.resize(need);
            dx.resize(need);
            dy.resize(need);
            dz.resize(need);
          }
        }
        block(p0, p1, lo, own);
        p0 = p1;
      }
    };
    // Halo: springs from lower nodes before a into [a, b), in ascending order (as in a serial
    // sweep), with the old positions.
    if (a < b) sweep(std::max(0, a - up_span_), a, a, false);
    if (xw) {
#pragma omp barrier
    }
    if (a < b) sweep(a, b, a, true);
    if (xw) {
#pragma omp barrier
      std::copy(defer.begin(), defer.end(), xw + 3 * static_cast<size_t>(a));
    }
  }
}

Eigen::VectorXd MassSpringModel::spring_forces(const Eigen::VectorXd& x) const {
  check(x);
  Eigen::VectorXd f(3 * static_cast<Eigen::Index>(num_nodes()));
  double* fp = f.data();
  spring_sweep(x.data(), nullptr, [fp](int i, double ax, double ay, double az, double*) {
    fp[3 * static_cast<size_t>(i)] = ax;
    fp[3 * static_cast<size_t>(i) + 1] = ay;
    fp[3 * static_cast<size_t>(i) + 2] = az;
  });
  return f;
}

void MassSpringModel::symplectic_euler_step(Eigen::VectorXd& x, Eigen::VectorXd& v, double dt,
                                            const Eigen::VectorXd& minv,
                                            const Eigen::VectorXd& f_ext) const {
  check(x);
  if (v.size() != x.size() || minv.size() != x.size() || f_ext.size() != x.size())
    throw InputError("symplectic_euler_step: v, minv and f_ext must have 3N entries");
  double* xp = x.data();
  double* vp = v.data();
  const double* mp = minv.data();
  const double* fe = f_ext.data();
  if (corrective_) {
    const Eigen::VectorXd f = forces(x);
    const double* fp = f.data();
    const Eigen::Index m = x.size();
#pragma omp parallel for schedule(static) if (m > 3 * kMinParallel)
    for (Eigen::Index d = 0; d < m; ++d) {
      vp[d] += dt * mp[d] * (fp[d] + fe[d]);
      xp[d] += dt * vp[d];
    }
    return;
  }
  if (const LatticeSprings* L = lattice()) {
    lattice_symplectic_euler(*L, xp, vp, dt, mp, fe);
    return;
  }
  // Fused: once node i's force is complete no later spring of this thread reads x_i, so it is
  // updated in place (the sweep defers the nodes other threads still read).
  spring_sweep(xp, xp, [=](int i, double ax, double ay, double az, double* xo) {
    const size_t k = 3 * static_cast<size_t>(i);
    const double f[3] = {ax, ay, az};
    for (int r = 0; r < 3; ++r) {
      vp[k + r] += dt * mp[k + r] * (f[r] + fe[k + r]);
      xo[r] = xp[k + r] + dt * vp[k + r];
    }
  });
}

const LatticeSprings* MassSpringModel::lattice() const {
  std::call_once(lattice_once_, [this] { lattice_ = lattice_springs(rest_, springs_); });
  return lattice_.get();
}

double MassSpringModel::fused_step_bytes() const {
  if (const LatticeSprings* L = lattice()) return lattice_step_bytes(*L);
  // springs: q (4) + k (8) + L0 (8); nodes: CSR pointer (4), x and v read + written (96),
  // minv and f_ext read (48).
  return 20.0 * static_cast<double>(up_q_.size()) + 148.0 * num_nodes();
}

void MassSpringModel::add_corrective_forces(const Eigen::VectorXd& x, Eigen::VectorXd& f) const {
  const CorrectiveSet& cs = *corrective_;
  const int nc = cs.num_corners();
  scatter::for_each_scheduled(
      *corrective_schedule_,
      [&](int e) {
        const Eigen::Matrix<double, 3, 8> fe = element_corrective_forces(cs, e, x, load_scale_);
        for (int a = 0; a < nc; ++a) f.segment<3>(3 * cs.corners(e, a)) += fe.col(a);
      },
      kMinParallelElements);
}

Eigen::VectorXd MassSpringModel::corrective_forces(const Eigen::VectorXd& x) const {
  check(x);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(3 * num_nodes());
  if (corrective_) add_corrective_forces(x, f);
  return f;
}

Eigen::VectorXd MassSpringModel::forces(const Eigen::VectorXd& x) const {
  Eigen::VectorXd f = spring_forces(x);
  if (corrective_) add_corrective_forces(x, f);
  return f;
}

Eigen::VectorXd MassSpringModel::energy_gradient(const Eigen::VectorXd& x) const {
  return -spring_forces(x);
}

MassSpringModel::~MassSpringModel() = default;

SparseMatrix MassSpringModel::tangent(const Eigen::VectorXd& x) const {
  SparseMatrix K;
  assemble(x, true, K);
  return K;
}
void MassSpringModel::tangent_into(const Eigen::VectorXd& x, SparseMatrix& K) const {
  assemble(x, true, K);
}
SparseMatrix MassSpringModel::energy_hessian(const Eigen::VectorXd& x) const {
  SparseMatrix K;
  assemble(x, false, K);
  return K;
}

Eigen::VectorXd lumped_masses(const mesh::HexMesh& mesh, double rho) {
  mesh::validate_density(rho);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.num_nodes());
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const double mb = rho * mesh::brick_volume(mesh, b) / 8;  // rho V0 / 8 per corner
    for (int a = 0; a < 8; ++a) m(mesh.bricks(b, a)) += mb;
  }
  return m;
}

std::unique_ptr<MassSpringModel> make_model(const mesh::HexMesh& mesh,
                                            const mesh::Material& material,
                                            const ModelOptions& opt) {
  mesh::validate(material);
  if (opt.kind == ModelKind::vangelder)
    mesh::validate(mesh);  // tetrahedra of general trilinear bricks
  else
    validate_bricks(mesh);
  Eigen::VectorXd m = lumped_masses(mesh, material.rho);
  if (opt.kind == ModelKind::vangelder) {
    return std::make_unique<MassSpringModel>(
        mesh.nodes, vangelder_springs_3d(mesh, material.E, material.nu, opt.tets_per_brick),
        std::move(m));
  }
  std::optional<CorrectiveSet> cs = corrective_elements(mesh, material, opt);
  return std::make_unique<MassSpringModel>(
      mesh.nodes, baudet_springs(mesh, material.E, material.nu, opt.negative_stiffness),
      std::move(m), std::move(cs));
}

std::optional<CorrectiveSet> corrective_elements(const mesh::HexMesh& mesh,
                                                 const mesh::Material& material,
                                                 const ModelOptions& opt) {
  if (opt.kind != ModelKind::baudet || opt.rule == CorrectiveRule::none) return std::nullopt;
  CorrectiveSet cs = baudet_corrective(mesh, material.E, material.nu, opt.rule);
  if (opt.rule == CorrectiveRule::applied && opt.applied_face_forces.size() > 0)
    set_applied_face_forces(cs, opt.applied_face_forces);
  return cs;
}

ModelOptions with_problem_loads(const mesh::Problem& problem, const mesh::HexMesh& bricks,
                                ModelOptions opt) {
  if (opt.kind != ModelKind::baudet || opt.rule != CorrectiveRule::applied ||
      opt.applied_face_forces.size() > 0)
    return opt;
  // make_model's own checks first, so that its errors come before any of the loads'.
  mesh::validate(problem.material);
  validate_bricks(bricks);
  opt.applied_face_forces = applied_face_forces(bricks, mesh::consistent_nodal_loads(problem));
  return opt;
}

std::unique_ptr<MassSpringModel> make_model(const mesh::Problem& problem, const ModelOptions& opt) {
  return make_model(problem.mesh, problem.material, with_problem_loads(problem, problem.mesh, opt));
}

std::unique_ptr<MassSpringModel> make_baudet_model_2d(const RectMesh& mesh,
                                                      const mesh::Material& material,
                                                      CorrectiveRule rule) {
  mesh::validate(material);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(mesh.num_nodes());
  for (int c = 0; c < mesh.num_cells(); ++c)
    for (int a = 0; a < 4; ++a) m(mesh.cells(c, a)) += material.rho * mesh.sizes.row(c).prod() / 4;
  std::optional<CorrectiveSet> cs;
  if (rule != CorrectiveRule::none) cs = baudet_corrective_2d(mesh, material.E, material.nu, rule);
  return std::make_unique<MassSpringModel>(embed_2d(mesh.nodes),
                                           baudet_springs_2d(mesh, material.E, material.nu),
                                           std::move(m), std::move(cs), true);
}

std::unique_ptr<MassSpringModel> make_vangelder_model_2d(const Eigen::MatrixX2d& nodes,
                                                         const Eigen::MatrixX3i& triangles,
                                                         const mesh::Material& material) {
  SpringSet s = vangelder_springs_2d(nodes, triangles, material.E, material.nu);
  mesh::validate_density(material.rho);
  Eigen::VectorXd m = Eigen::VectorXd::Zero(nodes.rows());
  for (Eigen::Index t = 0; t < triangles.rows(); ++t) {
    const Eigen::Vector2d e1 = nodes.row(triangles(t, 1)) - nodes.row(triangles(t, 0));
    const Eigen::Vector2d e2 = nodes.row(triangles(t, 2)) - nodes.row(triangles(t, 0));
    const double area = 0.5 * std::abs(e1.x() * e2.y() - e1.y() * e2.x());
    for (int v = 0; v < 3; ++v) m(triangles(t, v)) += material.rho * area / 3;
  }
  return std::make_unique<MassSpringModel>(embed_2d(nodes), std::move(s), std::move(m),
                                           std::nullopt, true);
}

}  // namespace mssfem::mss
