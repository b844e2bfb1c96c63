// Structure-of-arrays explicit step of a box lattice (issue 6, item 1): one kernel body over
// 8-lane vectors, instantiated with AVX-512 intrinsics and with plain 8-element loops that the
// compiler vectorises for AVX2 or the baseline target.
#include "lattice_soa.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cmath>

namespace mssfem::mss {

namespace {
constexpr int kBlock = 256;  // thread ranges start at multiples of this many nodes
constexpr int kAhead = 16;   // chunks of stiffnesses prefetched ahead (kb is padded for them)
}  // namespace

LatticeSoA lattice_soa(const LatticeSprings& L) {
  LatticeSoA s;
  s.n = L.n;
  s.dirs = L.dirs;
  s.span = L.span;
  s.off = L.off;
  s.L0 = L.L0;
  s.len = (L.n + 7) / 8 * 8 + (L.span + 7) / 8 * 8 + 8;
  s.kb.assign(static_cast<size_t>(s.len + 8 * kAhead) * static_cast<size_t>(L.dirs), 0.0);
  for (int d = 0; d < L.dirs; ++d)
    for (int p = 0; p < L.n; ++p)
      s.kb[(static_cast<size_t>(p / 8) * static_cast<size_t>(L.dirs) + static_cast<size_t>(d)) * 8 +
           static_cast<size_t>(p % 8)] =
          L.k[static_cast<size_t>(d) * static_cast<size_t>(L.n) + static_cast<size_t>(p)];
  return s;
}

double lattice_soa_step_bytes(const LatticeSoA& L) {
  return (8.0 * L.dirs + 144.0) * L.n;
}

namespace {

// The operations carry the AVX-512 target and are inlined where sweep_avx512 is flattened; the
// generic template bodies that use them are only ever called from there, so their vector
// arguments never cross a non-AVX-512 call boundary (hence -Wpsabi is off here).
#pragma GCC diagnostic ignored "-Wpsabi"
#define MSSFEM_AVX512 __attribute__((target("avx512f,avx512dq,avx512vl"))) inline

/// 8 doubles with AVX-512 intrinsics; 1/l by the 14-bit estimate and two Newton steps
/// (relative error ~1e-16, as sqrt and a division).
struct Avx512 {
  using V = __m512d;
  MSSFEM_AVX512 static V load(const double* p) { return _mm512_loadu_pd(p); }
  MSSFEM_AVX512 static void store(double* p, V a) { _mm512_storeu_pd(p, a); }
  MSSFEM_AVX512 static V set1(double a) { return _mm512_set1_pd(a); }
  MSSFEM_AVX512 static V zero() { return _mm512_setzero_pd(); }
  MSSFEM_AVX512 static V add(V a, V b) { return _mm512_add_pd(a, b); }
  MSSFEM_AVX512 static V sub(V a, V b) { return _mm512_sub_pd(a, b); }
  MSSFEM_AVX512 static V mul(V a, V b) { return _mm512_mul_pd(a, b); }
  MSSFEM_AVX512 static V fma(V a, V b, V c) { return _mm512_fmadd_pd(a, b, c); }
  /// k (1 - L0 / l) with l^2 = l2, 0 where l2 = 0.
  MSSFEM_AVX512 static V coefficient(V l2, V k, double L0) {
    const V h = _mm512_mul_pd(_mm512_set1_pd(0.5), l2), th = _mm512_set1_pd(1.5);
    V r = _mm512_maskz_rsqrt14_pd(0xFF, l2);  // (the unmasked form trips -Wmaybe-uninitialized)
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
    return _mm512_maskz_mov_pd(_mm512_cmp_pd_mask(l2, _mm512_setzero_pd(), _CMP_GT_OQ),
                               _mm512_fnmadd_pd(k, _mm512_mul_pd(_mm512_set1_pd(L0), r), k));
  }
  /// ring[(s + i) mod R] -= f[i] for the lanes i in `mask`; s < R.
  MSSFEM_AVX512 static void ring_sub(double* ring, int R, int s, V f, unsigned mask) {
    if (mask == 0xFF && s + 8 <= R) {
      _mm512_storeu_pd(ring + s, _mm512_sub_pd(_mm512_loadu_pd(ring + s), f));
      return;
    }
    const unsigned in = s + 8 <= R ? 0xFFu : (1u << (R - s)) - 1;
    const auto lo = static_cast<__mmask8>(mask & in), hi = static_cast<__mmask8>(mask & ~in);
    if (lo)
      _mm512_mask_storeu_pd(ring + s, lo, _mm512_sub_pd(_mm512_maskz_loadu_pd(lo, ring + s), f));
    if (hi)
      _mm512_mask_storeu_pd(ring + s - R, hi,
                            _mm512_sub_pd(_mm512_maskz_loadu_pd(hi, ring + s - R), f));
  }
  /// [prev[7], cur[0], ..., cur[6]]: the forces of the +1 springs on their upper nodes.
  MSSFEM_AVX512 static V shift1(V prev, V cur) {
    return _mm512_castsi512_pd(
        _mm512_maskz_alignr_epi64(0xFF, _mm512_castpd_si512(cur), _mm512_castpd_si512(prev), 7));
  }
  MSSFEM_AVX512 static void prefetch(const double* p) {
    _mm_prefetch(reinterpret_cast<const char*>(p), _MM_HINT_T0);
  }
};

#undef MSSFEM_AVX512

/// 8 doubles as plain loops (vectorised by the compiler for the caller's target).
struct Lanes {
  struct V {
    double a[8];
  };
#define MSSFEM_LANES(expr)                     \
  V r;                                         \
  for (int i = 0; i < 8; ++i) r.a[i] = (expr); \
  return r
  static V load(const double* p) {
    MSSFEM_LANES(p[i]);
  }
  static void store(double* p, const V& a) {
    for (int i = 0; i < 8; ++i) p[i] = a.a[i];
  }
  static V set1(double c) {
    MSSFEM_LANES(c);
  }
  static V zero() {
    MSSFEM_LANES(0.0);
  }
  static V add(const V& x, const V& y) {
    MSSFEM_LANES(x.a[i] + y.a[i]);
  }
  static V sub(const V& x, const V& y) {
    MSSFEM_LANES(x.a[i] - y.a[i]);
  }
  static V mul(const V& x, const V& y) {
    MSSFEM_LANES(x.a[i] * y.a[i]);
  }
  static V fma(const V& x, const V& y, const V& z) {
    MSSFEM_LANES(x.a[i] * y.a[i] + z.a[i]);
  }
  static V coefficient(const V& l2, const V& k, double L0) {
    MSSFEM_LANES(l2.a[i] > 0 ? k.a[i] - k.a[i] * (L0 / std::sqrt(l2.a[i])) : 0.0);
  }
  static void ring_sub(double* ring, int R, int s, const V& f, unsigned mask) {
    for (int i = 0; i < 8; ++i)
      if (mask >> i & 1u) ring[s + i < R ? s + i : s + i - R] -= f.a[i];
  }
  static V shift1(const V& prev, const V& cur) {
    MSSFEM_LANES(i == 0 ? prev.a[7] : cur.a[i - 1]);
  }
  static void prefetch(const double*) {}
#undef MSSFEM_LANES
};

/// Per-thread ring of force accumulators (R nodes per axis: the span of one chunk's springs).
struct Ring {
  int R = 0;
  std::vector<double> a[3];
};

/// Springs of the 8 lower nodes p..p+7 (ring slot sp = p mod R): the force on the upper node of
/// each is subtracted in the ring; the sum over directions of the forces on the lower nodes is
/// returned in F (model.md section 1: F = c (x_q - x_p), c = k (l - L0) / l). The springs of
/// direction d1 (offset 1, if any) bypass the ring: their forces are returned in F1, and the
/// caller adds them to the upper nodes shifted by one lane (a store and a reload overlapping it
/// would stall store forwarding). In the halo (kHalo) only upper nodes >= a are accumulated and
/// F is not formed.
template <class O, bool kHalo>
__attribute__((always_inline)) inline void chunk(const LatticeSoA& L, const SoAState& st, int p,
                                                 int sp, Ring& ring, int a, int d1,
                                                 typename O::V* F, typename O::V* F1) {
  using V = typename O::V;
  const double *X = st.x[0], *Y = st.x[1], *Z = st.x[2];
  const V px = O::load(X + p), py = O::load(Y + p), pz = O::load(Z + p);
  V ax = O::zero(), ay = O::zero(), az = O::zero();
  const double* kb = L.kb.data() + static_cast<size_t>(p / 8) * static_cast<size_t>(L.dirs) * 8;
  if (!kHalo)
    for (int d = 0; d < L.dirs; ++d) O::prefetch(kb + static_cast<size_t>(kAhead * L.dirs + d) * 8);
  for (int d = 0; d < L.dirs; ++d) {
    const int o = L.off[static_cast<size_t>(d)];
    unsigned mask = 0xFF;
    if (kHalo && p + o < a && d != d1) {
      if (a - p - o >= 8) continue;
      mask = (0xFFu << (a - p - o)) & 0xFFu;
    }
    const V ex = O::sub(O::load(X + p + o), px), ey = O::sub(O::load(Y + p + o), py),
            ez = O::sub(O::load(Z + p + o), pz);
    const V l2 = O::fma(ex, ex, O::fma(ey, ey, O::mul(ez, ez)));
    const V c = O::coefficient(l2, O::load(kb + 8 * d), L.L0[static_cast<size_t>(d)]);
    const V fx = O::mul(c, ex), fy = O::mul(c, ey), fz = O::mul(c, ez);
    if (!kHalo) {
      ax = O::add(ax, fx);
      ay = O::add(ay, fy);
      az = O::add(az, fz);
    }
    if (d == d1) {
      F1[0] = fx;
      F1[1] = fy;
      F1[2] = fz;
      continue;
    }
    int s = sp + o;
    if (s >= ring.R) s -= ring.R;
    O::ring_sub(ring.a[0].data(), ring.R, s, fx, mask);
    O::ring_sub(ring.a[1].data(), ring.R, s, fy, mask);
    O::ring_sub(ring.a[2].data(), ring.R, s, fz, mask);
  }
  if (!kHalo) {
    F[0] = ax;
    F[1] = ay;
    F[2] = az;
  }
}

/// Thread range [a, b) (multiples of 8): first the springs of the lower nodes before a that
/// reach [a, b) (the halo, with the old positions), then, after a barrier, its own chunks in
/// order, each chunk's nodes complete and updated at once; positions of [a, a + span), which the
/// previous thread still reads, are written after a final barrier. Every node's force sums the
/// same springs in the same order for any thread count.
template <class O>
__attribute__((always_inline)) inline void sweep_body(const LatticeSoA& L, const SoAState& st,
                                                      double dt, int a, int b) {
  using V = typename O::V;
  Ring ring;
  ring.R = (L.span + 16 + 7) / 8 * 8;  // live slots: [p, p + span + 8) at chunk p
  for (auto& r : ring.a) r.assign(static_cast<size_t>(ring.R), 0.0);
  const int defer_end = std::min(b, a + (L.span + 7) / 8 * 8);
  std::vector<double> defer[3];
  for (auto& r : defer) r.resize(static_cast<size_t>(std::max(0, defer_end - a)));
  int d1 = -1;
  for (int d = 0; d < L.dirs; ++d)
    if (L.off[static_cast<size_t>(d)] == 1) d1 = d;
  V F[3], F1[3] = {O::zero(), O::zero(), O::zero()}, prev1[3];
  if (a < b)
    for (int p = std::max(0, (a - L.span) / 8 * 8); p < a; p += 8)
      chunk<O, true>(L, st, p, p % ring.R, ring, a, d1, F, F1);
  for (int r = 0; r < 3; ++r) prev1[r] = F1[r];  // lane 7: the spring a - 1 -> a
#pragma omp barrier
  const V vdt = O::set1(dt);
  for (int p = a, sp = a % ring.R; p < b; p += 8, sp = sp + 8 == ring.R ? 0 : sp + 8) {
    chunk<O, false>(L, st, p, sp, ring, a, d1, F, F1);
    for (int r = 0; r < 3; ++r) {
      double* acc = ring.a[r].data() + sp;
      const V f = O::sub(O::add(F[r], O::load(acc)), O::shift1(prev1[r], F1[r]));
      prev1[r] = F1[r];
      O::store(acc, O::zero());
      const V v = O::fma(O::mul(vdt, O::load(st.minv[r] + p)), O::add(f, O::load(st.f_ext[r] + p)),
                         O::load(st.v[r] + p));
      O::store(st.v[r] + p, v);
      const V xn = O::fma(vdt, v, O::load(st.x[r] + p));
      O::store(p < defer_end ? defer[r].data() + (p - a) : st.x[r] + p, xn);
    }
  }
#pragma omp barrier
  for (int r = 0; r < 3; ++r) std::copy(defer[r].begin(), defer[r].end(), st.x[r] + a);
}

using SweepFn = void (*)(const LatticeSoA&, const SoAState&, double, int, int);

__attribute__((target("avx512f,avx512dq,avx512vl,prefer-vector-width=512"), flatten)) void
sweep_avx512(const LatticeSoA& L, const SoAState& st, double dt, int a, int b) {
  sweep_body<Avx512>(L, st, dt, a, b);
}

__attribute__((target("avx2,fma"))) void sweep_avx2(const LatticeSoA& L, const SoAState& st,
                                                    double dt, int a, int b) {
  sweep_body<Lanes>(L, st, dt, a, b);
}

void sweep_generic(const LatticeSoA& L, const SoAState& st, double dt, int a, int b) {
  sweep_body<Lanes>(L, st, dt, a, b);
}

SweepFn sweep_kernel() {
  return for_simd_level<SweepFn>(&sweep_avx512, &sweep_avx2, &sweep_generic);
}

}  // namespace

void lattice_soa_symplectic_euler(const LatticeSoA& L, const SoAState& s, double dt) {
  const SweepFn kernel = sweep_kernel();
  for_thread_ranges((L.n + 7) / 8 * 8, L.span, kBlock,
                    [&](int a, int b) { kernel(L, s, dt, a, b); });
}

}  // namespace mssfem::mss
