// Direction-major spring layout of a box lattice and its fused explicit step.
#include "lattice/lattice_springs.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <map>

namespace mssfem::mss {

std::unique_ptr<LatticeSprings> lattice_springs(const Eigen::VectorXd& rest,
                                                const SpringSet& springs) {
  const Eigen::Index n = rest.size() / 3;
  if (n < 2 || springs.num_springs() == 0) return nullptr;
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> X(rest.data(),
                                                                                      n, 3);
  const Eigen::Vector3d lo = X.colwise().minCoeff().transpose();
  const Eigen::Vector3d hi = X.colwise().maxCoeff().transpose();
  // Lattice spacing per axis: the grid-order neighbours i + 1, i + ni, i + ni nj.
  std::array<long long, 3> dim{1, 1, 1};
  Eigen::Vector3d h = Eigen::Vector3d::Ones();
  long long stride = 1;
  for (int a = 0; a < 3; ++a) {
    const double extent = hi(a) - lo(a);
    if (extent > 0) {
      if (stride >= n) return nullptr;
      h(a) = X(stride, a) - X(0, a);
      if (!(h(a) > 0)) return nullptr;
      dim[static_cast<size_t>(a)] = std::llround(extent / h(a)) + 1;
    }
    stride *= dim[static_cast<size_t>(a)];
  }
  if (stride != n || n > (1LL << 30)) return nullptr;
  const long long ni = dim[0], nj = dim[1];
  const auto index = [&](Eigen::Index p, std::array<long long, 3>& ijk) {
    for (int a = 0; a < 3; ++a) {
      const double q = (X(p, a) - lo(a)) / h(a);
      ijk[static_cast<size_t>(a)] = std::llround(q);
      if (std::abs(q - static_cast<double>(ijk[static_cast<size_t>(a)])) > 1e-9) return false;
    }
    return ijk[0] + ni * (ijk[1] + nj * ijk[2]) == p;
  };
  std::array<long long, 3> ijk{};
  for (Eigen::Index p = 0; p < n; ++p)
    if (!index(p, ijk)) return nullptr;  // not a full lattice in grid order

  auto L = std::make_unique<LatticeSprings>();
  L->n = static_cast<int>(n);
  std::map<long long, int> dir_of;  // upper - lower node -> direction
  std::vector<std::pair<int, int>> slot(static_cast<size_t>(springs.num_springs()));
  for (int s = 0; s < springs.num_springs(); ++s) {
    const int p = std::min(springs.nodes(s, 0), springs.nodes(s, 1));
    const int q = std::max(springs.nodes(s, 0), springs.nodes(s, 1));
    std::array<long long, 3> a{}, b{};
    index(p, a);
    index(q, b);
    for (int c = 0; c < 3; ++c)
      if (std::abs(b[static_cast<size_t>(c)] - a[static_cast<size_t>(c)]) > 1) return nullptr;
    const long long o = q - p;
    auto it = dir_of.find(o);
    if (it == dir_of.end()) {
      if (L->dirs == LatticeSprings::kMaxDirections) return nullptr;
      it = dir_of.emplace(o, L->dirs).first;
      L->off[static_cast<size_t>(L->dirs)] = static_cast<int>(o);
      L->L0[static_cast<size_t>(L->dirs)] = springs.rest_length(s);
      ++L->dirs;
    }
    const double L0 = L->L0[static_cast<size_t>(it->second)];
    if (std::abs(springs.rest_length(s) - L0) > 1e-12 * L0) return nullptr;
    slot[static_cast<size_t>(s)] = {it->second, p};
  }
  if (static_cast<double>(L->dirs) * static_cast<double>(n) > 1.5 * springs.num_springs())
    return nullptr;
  L->k.assign(static_cast<size_t>(L->dirs) * static_cast<size_t>(n), 0.0);
  for (int s = 0; s < springs.num_springs(); ++s) {
    const auto [d, p] = slot[static_cast<size_t>(s)];
    L->k[static_cast<size_t>(d) * static_cast<size_t>(n) + static_cast<size_t>(p)] += springs.k(s);
  }
  for (int d = 0; d < L->dirs; ++d) L->span = std::max(L->span, L->off[static_cast<size_t>(d)]);
  return L;
}

double lattice_step_bytes(const LatticeSprings& L) {
  return (8.0 * L.dirs + 144.0) * L.n;
}

namespace {

constexpr int kBlock = 256;  // nodes per block; thread ranges and blocks start at multiples

/// Per-thread state: force accumulators of a ring of R nodes (R >= span + 2 kBlock, a multiple
/// of kBlock, so a block's slots are contiguous) and one block's spring forces.
struct Scratch {
  int R = 0;
  std::vector<double> ax, ay, az;  // ring, N
  std::vector<double> fx, fy, fz;  // kBlock, N: force on the lower node of each spring
};

// acc[ring(q0 + i)] += sign F[i], i in [0, m): contiguous runs split where the ring wraps.
__attribute__((always_inline)) inline void ring_add(std::vector<double>& acc, int R, long long q0,
                                                    int m, const double* __restrict F,
                                                    double sign) {
  int s = static_cast<int>(q0 % R);
  int done = 0;
  while (done < m) {
    const int run = std::min(m - done, R - s);
    double* __restrict a = acc.data() + s;
    const double* __restrict f = F + done;
#pragma omp simd
    for (int i = 0; i < run; ++i) a[i] += sign * f[i];
    done += run;
    s = 0;
  }
}

/// Springs i in [i0, m) of one direction: F_i = c (x_q - x_p), c = k (l - L0) / l (model.md
/// section 1), into the block's fx, fy, fz; vectorised by the compiler for the caller's target.
__attribute__((always_inline)) inline void spring_forces_simd(
    int i0, int m, const double* __restrict xp, const double* __restrict xq,
    const double* __restrict kp, double L0, double* __restrict fx, double* __restrict fy,
    double* __restrict fz) {
#pragma omp simd
  for (int i = i0; i < m; ++i) {
    const double ex = xq[3 * i] - xp[3 * i], ey = xq[3 * i + 1] - xp[3 * i + 1],
                 ez = xq[3 * i + 2] - xp[3 * i + 2];
    const double l = std::sqrt(ex * ex + ey * ey + ez * ez);
    const double c = l > 0 ? kp[i] * (l - L0) / l : 0.0;
    fx[i] = c * ex;
    fy[i] = c * ey;
    fz[i] = c * ez;
  }
}

/// 8 interleaved (x, y, z) triples from p, as three vectors of x, y and z.
__attribute__((target("avx512f,avx512dq,avx512vl"), always_inline)) inline void split3_avx512(
    const double* p, __m512d& X, __m512d& Y, __m512d& Z) {
  const __m512i ix1 = _mm512_setr_epi64(0, 3, 6, 9, 12, 15, 0, 0);
  const __m512i ix2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 5, 10, 13);
  const __m512i iy1 = _mm512_setr_epi64(1, 4, 7, 10, 13, 0, 0, 0);
  const __m512i iy2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 8, 11, 14);
  const __m512i iz1 = _mm512_setr_epi64(2, 5, 8, 11, 14, 0, 0, 0);
  const __m512i iz2 = _mm512_setr_epi64(0, 1, 2, 3, 4, 9, 12, 15);
  const __m512d a = _mm512_loadu_pd(p), b = _mm512_loadu_pd(p + 8), c = _mm512_loadu_pd(p + 16);
  X = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, ix1, b), ix2, c);
  Y = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, iy1, b), iy2, c);
  Z = _mm512_permutex2var_pd(_mm512_permutex2var_pd(a, iz1, b), iz2, c);
}

/// The force loop of block_forces with AVX-512 intrinsics, 8 springs per step: positions
/// de-interleaved by two-source permutes, 1/l by the 14-bit estimate and two Newton steps
/// (relative error ~1e-16, as sqrt and a division), c = k (1 - L0 / l); the tail by
/// spring_forces_simd.
__attribute__((target("avx512f,avx512dq,avx512vl"))) inline void spring_forces_avx512(
    int m, const double* __restrict xp, const double* __restrict xq, const double* __restrict kp,
    double L0, double* __restrict fx, double* __restrict fy, double* __restrict fz) {
  __m512d px, py, pz, qx, qy, qz;
  const __m512d l0 = _mm512_set1_pd(L0), half = _mm512_set1_pd(0.5),
                three_halves = _mm512_set1_pd(1.5), zero = _mm512_setzero_pd();
  int i = 0;
  for (; i + 8 <= m; i += 8) {
    split3_avx512(xp + 3 * i, px, py, pz);
    split3_avx512(xq + 3 * i, qx, qy, qz);
    const __m512d ex = _mm512_sub_pd(qx, px), ey = _mm512_sub_pd(qy, py),
                  ez = _mm512_sub_pd(qz, pz);
    const __m512d l2 = _mm512_fmadd_pd(ex, ex, _mm512_fmadd_pd(ey, ey, _mm512_mul_pd(ez, ez)));
    const __m512d h = _mm512_mul_pd(half, l2);
    __m512d r = _mm512_maskz_rsqrt14_pd(0xFF, l2);
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, three_halves));
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, three_halves));
    const __m512d k = _mm512_loadu_pd(kp + i);
    const __m512d c = _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(l2, zero, _CMP_GT_OQ),
                                          _mm512_fnmadd_pd(k, _mm512_mul_pd(l0, r), k));
    _mm512_storeu_pd(fx + i, _mm512_mul_pd(c, ex));
    _mm512_storeu_pd(fy + i, _mm512_mul_pd(c, ey));
    _mm512_storeu_pd(fz + i, _mm512_mul_pd(c, ez));
  }
  spring_forces_simd(i, m, xp, xq, kp, L0, fx, fy, fz);
}

/// Springs of lower nodes [p0, p1) of direction-major `L`; their forces go to the nodes in
/// [lo, hi) only (both ends). Per direction: the block's forces c d (c = k (l - L0) / l,
/// d = x_q - x_p, model.md section 1), added to p and subtracted from q = p + off.
template <bool kAvx512>
__attribute__((always_inline)) inline void block_forces(const LatticeSprings& L, const double* x,
                                                        int p0, int p1, int lo, int hi,
                                                        Scratch& S) {
  const int n = L.n;
  for (int d = 0; d < L.dirs; ++d) {
    const int o = L.off[static_cast<size_t>(d)];
    const double L0 = L.L0[static_cast<size_t>(d)];
    const double* __restrict k = L.k.data() + static_cast<size_t>(d) * n;
    const int m = std::max(0, std::min(p1, n - o) - p0);  // upper node inside the lattice
    double* __restrict fx = S.fx.data();
    double* __restrict fy = S.fy.data();
    double* __restrict fz = S.fz.data();
    const double* __restrict xp = x + 3 * static_cast<size_t>(p0);
    const double* __restrict xq = x + 3 * (static_cast<size_t>(p0) + o);
    const double* __restrict kp = k + p0;
    if constexpr (kAvx512) {
      spring_forces_avx512(m, xp, xq, kp, L0, fx, fy, fz);
    } else {
      spring_forces_simd(0, m, xp, xq, kp, L0, fx, fy, fz);
    }
    // + on the lower nodes p in [lo, hi), - on the upper nodes p + o in [lo, hi).
    const int a0 = std::max(p0, lo), a1 = std::min(p0 + m, hi);
    if (a1 > a0) {
      ring_add(S.ax, S.R, a0, a1 - a0, fx + (a0 - p0), 1.0);
      ring_add(S.ay, S.R, a0, a1 - a0, fy + (a0 - p0), 1.0);
      ring_add(S.az, S.R, a0, a1 - a0, fz + (a0 - p0), 1.0);
    }
    const int b0 = std::max(p0, lo - o), b1 = std::min(p0 + m, hi - o);
    if (b1 > b0) {
      ring_add(S.ax, S.R, static_cast<long long>(b0) + o, b1 - b0, fx + (b0 - p0), -1.0);
      ring_add(S.ay, S.R, static_cast<long long>(b0) + o, b1 - b0, fy + (b0 - p0), -1.0);
      ring_add(S.az, S.R, static_cast<long long>(b0) + o, b1 - b0, fz + (b0 - p0), -1.0);
    }
  }
}

/// Nodes [p0, p1) are complete: v += dt minv (f + f_ext), x += dt v, into xo (x itself or the
/// deferred copy), and their ring slots are cleared.
__attribute__((always_inline)) inline void block_update(int p0, int p1, const double* x, double* xo,
                                                        double* v, double dt, const double* minv,
                                                        const double* fe, Scratch& S) {
  const int s0 = p0 % S.R, m = p1 - p0;
  double* __restrict ax = S.ax.data() + s0;
  double* __restrict ay = S.ay.data() + s0;
  double* __restrict az = S.az.data() + s0;
  const size_t b = 3 * static_cast<size_t>(p0);
  double* __restrict vv = v + b;
  const double* __restrict xx = x + b;
  const double* __restrict mi = minv + b;
  const double* __restrict fx = fe + b;
#pragma omp simd
  for (int i = 0; i < m; ++i) {
    const double f[3] = {ax[i], ay[i], az[i]};
    for (int r = 0; r < 3; ++r) {
      const double vn = vv[3 * i + r] + dt * mi[3 * i + r] * (f[r] + fx[3 * i + r]);
      vv[3 * i + r] = vn;
      xo[3 * i + r] = xx[3 * i + r] + dt * vn;
    }
    ax[i] = ay[i] = az[i] = 0;
  }
}

/// Thread `t` of `nt`: nodes [a, b) (multiples of kBlock). First the springs of lower nodes in
/// the blocks before a that reach [a, b) (the halo, with the old positions), then, after a
/// barrier, its own blocks in order, each completed node updated at once; positions of
/// [a, a + span), which the previous thread still reads, are written after a final barrier.
/// Every node's force sums the same blocks in the same order for any thread count.
template <bool kAvx512>
__attribute__((always_inline)) inline void sweep_body(const LatticeSprings& L, double* x, double* v,
                                                      double dt, const double* minv,
                                                      const double* fe, int a, int b) {
  Scratch S;
  S.R = ((L.span + 2 * kBlock + kBlock - 1) / kBlock) * kBlock;
  S.ax.assign(static_cast<size_t>(S.R), 0.0);
  S.ay.assign(static_cast<size_t>(S.R), 0.0);
  S.az.assign(static_cast<size_t>(S.R), 0.0);
  S.fx.resize(kBlock);
  S.fy.resize(kBlock);
  S.fz.resize(kBlock);
  const int defer_end = std::min(b, a + L.span);
  std::vector<double> defer(3 * static_cast<size_t>(std::max(0, defer_end - a)));
  if (a < b)
    for (int p0 = std::max(0, (a - L.span) / kBlock * kBlock); p0 < a; p0 += kBlock)
      block_forces<kAvx512>(L, x, p0, std::min(p0 + kBlock, a), a, b, S);
#pragma omp barrier
  for (int p0 = a; p0 < b; p0 += kBlock) {
    const int p1 = std::min(p0 + kBlock, b);
    block_forces<kAvx512>(L, x, p0, p1, a, b, S);
    // Nodes of [p0, p1) below defer_end go to the deferred copy (split at most once).
    const int c = std::clamp(defer_end, p0, p1);
    if (c > p0)
      block_update(p0, c, x, defer.data() + 3 * static_cast<size_t>(p0 - a), v, dt, minv, fe, S);
    if (p1 > c) block_update(c, p1, x, x + 3 * static_cast<size_t>(c), v, dt, minv, fe, S);
  }
#pragma omp barrier
  std::copy(defer.begin(), defer.end(), x + 3 * static_cast<size_t>(a));
}

using SweepFn = void (*)(const LatticeSprings&, double*, double*, double, const double*,
                         const double*, int, int);

__attribute__((target("avx512f,avx512dq,avx512vl,prefer-vector-width=512"))) void sweep_avx512(
    const LatticeSprings& L, double* x, double* v, double dt, const double* minv, const double* fe,
    int a, int b) {
  sweep_body<true>(L, x, v, dt, minv, fe, a, b);
}

__attribute__((target("avx2,fma"))) void sweep_avx2(const LatticeSprings& L, double* x, double* v,
                                                    double dt, const double* minv, const double* fe,
                                                    int a, int b) {
  sweep_body<false>(L, x, v, dt, minv, fe, a, b);
}

void sweep_generic(const LatticeSprings& L, double* x, double* v, double dt, const double* minv,
                   const double* fe, int a, int b) {
  sweep_body<false>(L, x, v, dt, minv, fe, a, b);
}

SweepFn sweep_kernel() {
  return for_simd_level<SweepFn>(&sweep_avx512, &sweep_avx2, &sweep_generic);
}

}  // namespace

SimdLevel simd_level() {
  static const SimdLevel level = [] {
    __builtin_cpu_init();
    const char* env = std::getenv("MSSFEM_NO_AVX2");
    if (env && *env == '1') return SimdLevel::generic;
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
        __builtin_cpu_supports("avx512vl"))
      return SimdLevel::avx512;
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return SimdLevel::avx2;
    return SimdLevel::generic;
  }();
  return level;
}

void lattice_symplectic_euler(const LatticeSprings& L, double* x, double* v, double dt,
                              const double* minv, const double* f_ext) {
  const SweepFn kernel = sweep_kernel();
  for_thread_ranges(L.n, L.span, kBlock,
                    [&](int a, int b) { kernel(L, x, v, dt, minv, f_ext, a, b); });
}

}  // namespace mssfem::mss
