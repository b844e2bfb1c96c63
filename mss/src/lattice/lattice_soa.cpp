// Structure-of-arrays explicit step of a brick lattice, springs and corrective forces in one pass:
// one kernel body over 8-lane vectors, instantiated with AVX-512 intrinsics and with plain
// 8-element loops that the compiler vectorises for AVX2 or the baseline target.
#include "lattice/lattice_soa.hpp"

#include <immintrin.h>
#include <omp.h>

#include <algorithm>
#include <cmath>

namespace mssfem::mss {

namespace {

constexpr int kAhead = 16;   // chunks of stiffnesses prefetched ahead (kb is padded for them)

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
  /// k (1 - L0 / l) with l^2 = l2, 0 where l2 = 0; *l (if given) gets l.
  MSSFEM_AVX512 static V coefficient(V l2, V k, double L0, V* l = nullptr) {
    const V h = _mm512_mul_pd(_mm512_set1_pd(0.5), l2), th = _mm512_set1_pd(1.5);
    V r = _mm512_maskz_rsqrt14_pd(0xFF, l2);  // (the unmasked form trips -Wmaybe-uninitialized)
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
    const __mmask8 pos = _mm512_cmp_pd_mask(l2, _mm512_setzero_pd(), _CMP_GT_OQ);
    if (l) *l = _mm512_maskz_mul_pd(pos, l2, r);
    return _mm512_maskz_mov_pd(pos, _mm512_fnmadd_pd(k, _mm512_mul_pd(_mm512_set1_pd(L0), r), k));
  }
  /// 1 / sqrt(a) (a > 0) by the 14-bit estimate and two Newton steps.
  MSSFEM_AVX512 static V rsqrt(V a) {
    const V h = _mm512_mul_pd(_mm512_set1_pd(0.5), a), th = _mm512_set1_pd(1.5);
    V r = _mm512_maskz_rsqrt14_pd(0xFF, a);
    r = _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
    return _mm512_mul_pd(r, _mm512_fnmadd_pd(_mm512_mul_pd(h, r), r, th));
  }
  /// w > 0 ? a : b, per lane.
  MSSFEM_AVX512 static V select_pos(V w, V a, V b) {
    return _mm512_mask_blend_pd(_mm512_cmp_pd_mask(w, _mm512_setzero_pd(), _CMP_GT_OQ), b, a);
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
  static V coefficient(const V& l2, const V& k, double L0, V* l = nullptr) {
    if (l)
      for (int i = 0; i < 8; ++i) l->a[i] = std::sqrt(l2.a[i]);
    MSSFEM_LANES(l2.a[i] > 0 ? k.a[i] - k.a[i] * (L0 / std::sqrt(l2.a[i])) : 0.0);
  }
  static V rsqrt(const V& x) {
    MSSFEM_LANES(1.0 / std::sqrt(x.a[i]));
  }
  static V select_pos(const V& w, const V& x, const V& y) {
    MSSFEM_LANES(w.a[i] > 0 ? x.a[i] : y.a[i]);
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

/// Corner forces G[a] of the 8 bricks whose corner 0 is p..p+7 (zero where `active` is 0),
/// model.md section 4: g_i = mean edge vector along i, eps_i = |g_i| / L_i - 1, d_i = g_i / |g_i|,
/// J = det[g_i / L_i], F_i by the rule, f_j = sum_i c_ij F_i, G[a] = sum_j (2 s_j(a) - 1) f_j d_j.
template <class O>
__attribute__((always_inline)) inline void brick_forces(const LatticeSoA& L, const SoAState& st,
                                                        int p, typename O::V (*G)[3]) {
  using V = typename O::V;
  V xa[8][3];
  for (int a = 0; a < 8; ++a)
    for (int r = 0; r < 3; ++r) xa[a][r] = O::load(st.x[r] + p + L.corner[static_cast<size_t>(a)]);
  const V q = O::set1(0.25), one = O::set1(1.0), w = O::load(L.active.data() + p);
  V g[3][3], d[3][3], eps[3];
  for (int i = 0; i < 3; ++i) {
    const int bit = 1 << i;
    for (int r = 0; r < 3; ++r) {  // step 1: the 4 edges along i
      V s = O::zero();
      for (int a = 0; a < 8; ++a)
        if (!(a & bit)) s = O::add(s, O::sub(xa[a | bit][r], xa[a][r]));
      g[i][r] = O::mul(q, s);
    }
    const V l2 = O::select_pos(
        w, O::fma(g[i][0], g[i][0], O::fma(g[i][1], g[i][1], O::mul(g[i][2], g[i][2]))),
        one);  // unit length where no brick (no division by zero)
    const V rl = O::rsqrt(l2);
    for (int r = 0; r < 3; ++r) d[i][r] = O::mul(g[i][r], rl);
    eps[i] = O::sub(O::mul(O::mul(l2, rl), O::set1(L.inv_L[static_cast<size_t>(i)])), one);  // 2
  }
  V F[3];
  if (L.rule == CorrectiveRule::applied) {
    for (int i = 0; i < 3; ++i)
      F[i] = O::mul(O::set1(L.load_scale), O::load(L.applied[static_cast<size_t>(i)].data() + p));
  } else {
    V vol;  // lambda (J - 1) or lambda sum eps (step 3)
    if (L.rule == CorrectiveRule::deformation) {
      const V c0 = O::sub(O::mul(g[1][1], g[2][2]), O::mul(g[1][2], g[2][1]));
      const V c1 = O::sub(O::mul(g[1][2], g[2][0]), O::mul(g[1][0], g[2][2]));
      const V c2 = O::sub(O::mul(g[1][0], g[2][1]), O::mul(g[1][1], g[2][0]));
      const V det = O::fma(g[0][0], c0, O::fma(g[0][1], c1, O::mul(g[0][2], c2)));
      vol = O::mul(O::set1(L.lambda), O::sub(O::mul(det, O::set1(L.inv_V)), one));
    } else {
      vol = O::mul(O::set1(L.lambda), O::add(eps[0], O::add(eps[1], eps[2])));
    }
    for (int i = 0; i < 3; ++i)
      F[i] =
          O::mul(O::set1(L.area[static_cast<size_t>(i)]), O::fma(O::set1(2 * L.mu), eps[i], vol));
  }
  V h[3][3];  // f_j d_j, f_j = sum_i c_ij F_i
  for (int j = 0; j < 3; ++j) {
    V f = O::zero();
    for (int i = 0; i < 3; ++i)
      if (i != j) f = O::fma(O::set1(L.c[static_cast<size_t>(i)][static_cast<size_t>(j)]), F[i], f);
    f = O::mul(f, w);
    for (int r = 0; r < 3; ++r) h[j][r] = O::mul(f, d[j][r]);
  }
  for (int r = 0; r < 3; ++r) {  // step 4: G[a] = +-h_0 +- h_1 +- h_2
    const V A = O::add(h[1][r], h[2][r]), B = O::sub(h[1][r], h[2][r]);
    const V P[4] = {O::sub(O::zero(), A), B, O::sub(O::zero(), B), A};  // by (s_1, s_2)
    for (int a = 0; a < 8; ++a)
      G[a][r] = (a & 1) ? O::add(P[a >> 1], h[0][r]) : O::sub(P[a >> 1], h[0][r]);
  }
}

/// ring[(s + i) mod R] -= f[i] for the lanes i of a chunk at p whose target p + o + i is >= a
/// (all of them outside the halo), s = (sp + o) mod R.
template <class O, bool kHalo>
__attribute__((always_inline)) inline void ring_scatter(Ring& ring, int sp, int p, int o, int a,
                                                        const typename O::V* f) {
  unsigned mask = 0xFF;
  if (kHalo && p + o < a) {
    if (a - p - o >= 8) return;
    mask = (0xFFu << (a - p - o)) & 0xFFu;
  }
  int s = sp + o;
  if (s >= ring.R) s -= ring.R;
  for (int r = 0; r < 3; ++r) O::ring_sub(ring.a[r].data(), ring.R, s, f[r], mask);
}

/// Springs and bricks of the 8 lower nodes p..p+7 (ring slot sp = p mod R): the forces on the
/// upper nodes (of springs; of brick corners 2-7) are subtracted in the ring; the sum of the
/// forces on the lower nodes is returned in F (model.md section 1: F = c (x_q - x_p), c = k (l -
/// L0) / l, and brick corner 0). The springs of offset 1 (direction d1, if any) and brick corner
/// 1 bypass the ring: minus their forces on the +1 nodes are returned in F1, and the caller adds
/// them shifted by one lane (a store and a reload overlapping it would stall store forwarding).
/// In the halo (kHalo) only upper nodes >= a are accumulated and F is not formed. kEnergy: E gets
/// the energy 1/2 k (l - L0)^2 of each lower node's springs.
template <class O, bool kHalo, bool kBricks, bool kEnergy>
__attribute__((always_inline)) inline void chunk(const LatticeSoA& L, const SoAState& st, int p,
                                                 int sp, Ring& ring, int a, int d1,
                                                 typename O::V* F, typename O::V* F1,
                                                 typename O::V* E) {
  using V = typename O::V;
  const double *X = st.x[0], *Y = st.x[1], *Z = st.x[2];
  const V px = O::load(X + p), py = O::load(Y + p), pz = O::load(Z + p);
  V ax = O::zero(), ay = O::zero(), az = O::zero(), en = O::zero();
  if (kBricks) F1[0] = F1[1] = F1[2] = O::zero();
  const double* kb = L.kb.data() + static_cast<size_t>(p / 8) * static_cast<size_t>(L.dirs) * 8;
  if (!kHalo)
    for (int d = 0; d < L.dirs; ++d) O::prefetch(kb + static_cast<size_t>(kAhead * L.dirs + d) * 8);
  for (int d = 0; d < L.dirs; ++d) {
    const int o = L.off[static_cast<size_t>(d)];
    if (kHalo && p + o + 8 <= a && d != d1) continue;
    const V ex = O::sub(O::load(X + p + o), px), ey = O::sub(O::load(Y + p + o), py),
            ez = O::sub(O::load(Z + p + o), pz);
    const V l2 = O::fma(ex, ex, O::fma(ey, ey, O::mul(ez, ez)));
    const V k = O::load(kb + 8 * d);
    const double L0 = L.L0[static_cast<size_t>(d)];
    V l;
    const V c = O::coefficient(l2, k, L0, kEnergy ? &l : nullptr);
    if (kEnergy) {
      const V e = O::sub(l, O::set1(L0));
      en = O::fma(O::mul(O::set1(0.5), k), O::mul(e, e), en);
    }
    const V f[3] = {O::mul(c, ex), O::mul(c, ey), O::mul(c, ez)};
    if (!kHalo) {
      ax = O::add(ax, f[0]);
      ay = O::add(ay, f[1]);
      az = O::add(az, f[2]);
    }
    if (d == d1) {
      for (int r = 0; r < 3; ++r) F1[r] = f[r];
      continue;
    }
    ring_scatter<O, kHalo>(ring, sp, p, o, a, f);
  }
  if (kBricks) {
    V G[8][3];
    brick_forces<O>(L, st, p, G);
    if (!kHalo) {
      ax = O::add(ax, G[0][0]);
      ay = O::add(ay, G[0][1]);
      az = O::add(az, G[0][2]);
    }
    for (int r = 0; r < 3; ++r) F1[r] = O::sub(F1[r], G[1][r]);
    for (int c = 2; c < 8; ++c) {
      const V minus[3] = {O::sub(O::zero(), G[c][0]), O::sub(O::zero(), G[c][1]),
                          O::sub(O::zero(), G[c][2])};
      ring_scatter<O, kHalo>(ring, sp, p, L.corner[static_cast<size_t>(c)], a, minus);
    }
  }
  if (!kHalo) {
    F[0] = ax;
    F[1] = ay;
    F[2] = az;
    if (kEnergy) *E = en;
  }
}

/// Thread range [a, b) (multiples of 8): first the springs and bricks of the lower nodes before a
/// that reach [a, b) (the halo, with the old positions), then, after a barrier, its own chunks in
/// order, each chunk's nodes complete and updated at once; positions of [a, a + span), which the
/// previous thread still reads, are written after a final barrier. Every node's force sums the
/// same terms in the same order for any thread count.
template <class O, bool kBricks, bool kEnergy>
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
  V F[3], F1[3] = {O::zero(), O::zero(), O::zero()}, prev1[3], E = O::zero();
  if (a < b)
    for (int p = std::max(0, (a - L.span) / 8 * 8); p < a; p += 8) {
      if (!L.live[static_cast<size_t>(p / 8)]) {  // holes only: no spring, no brick
        F1[0] = F1[1] = F1[2] = O::zero();
        continue;
      }
      chunk<O, true, kBricks, false>(L, st, p, p % ring.R, ring, a, d1, F, F1, &E);
    }
  for (int r = 0; r < 3; ++r) prev1[r] = F1[r];  // lane 7: the +1 terms of a - 1 on a
#pragma omp barrier
  const V vdt = O::set1(dt), damp = O::set1(-st.alpha * dt);
  const bool out = st.force[0] != nullptr;
  for (int p = a, sp = a % ring.R; p < b; p += 8, sp = sp + 8 == ring.R ? 0 : sp + 8) {
    if (!L.live[static_cast<size_t>(p / 8)]) {
      // Holes only: their state stays zero, and the ring holds only the zero forces of
      // zero-stiffness springs.
      for (int r = 0; r < 3; ++r) {
        O::store(ring.a[r].data() + sp, O::zero());
        prev1[r] = O::zero();
        if (out && (!st.force_chunks || st.force_chunks[p / 8]))
          O::store(st.force[r] + p, O::zero());
      }
      if (kEnergy) O::store(st.energy + p, O::zero());
      continue;
    }
    chunk<O, false, kBricks, kEnergy>(L, st, p, sp, ring, a, d1, F, F1, &E);
    if (kEnergy) O::store(st.energy + p, E);
    for (int r = 0; r < 3; ++r) {
      double* acc = ring.a[r].data() + sp;
      const V f = O::sub(O::add(F[r], O::load(acc)), O::shift1(prev1[r], F1[r]));
      prev1[r] = F1[r];
      O::store(acc, O::zero());
      if (out && (!st.force_chunks || st.force_chunks[p / 8])) O::store(st.force[r] + p, f);
      const V v0 = O::load(st.v[r] + p);
      const V v = O::fma(O::mul(vdt, O::load(st.minv[r] + p)), O::add(f, O::load(st.f_ext[r] + p)),
                         O::fma(damp, v0, v0));
      O::store(st.v[r] + p, v);
      const V xn = O::fma(vdt, v, O::load(st.x[r] + p));
      O::store(p < defer_end ? defer[r].data() + (p - a) : st.x[r] + p, xn);
    }
  }
#pragma omp barrier
  for (int r = 0; r < 3; ++r) std::copy(defer[r].begin(), defer[r].end(), st.x[r] + a);
}

using SweepFn = void (*)(const LatticeSoA&, const SoAState&, double, int, int);

template <bool kBricks, bool kEnergy>
__attribute__((target("avx512f,avx512dq,avx512vl,prefer-vector-width=512"), flatten)) void
sweep_avx512(const LatticeSoA& L, const SoAState& st, double dt, int a, int b) {
  sweep_body<Avx512, kBricks, kEnergy>(L, st, dt, a, b);
}

template <bool kBricks, bool kEnergy>
__attribute__((target("avx2,fma"))) void sweep_avx2(const LatticeSoA& L, const SoAState& st,
                                                    double dt, int a, int b) {
  sweep_body<Lanes, kBricks, kEnergy>(L, st, dt, a, b);
}

template <bool kBricks, bool kEnergy>
void sweep_generic(const LatticeSoA& L, const SoAState& st, double dt, int a, int b) {
  sweep_body<Lanes, kBricks, kEnergy>(L, st, dt, a, b);
}

template <bool kBricks, bool kEnergy>
SweepFn sweep_kernel() {
  return for_simd_level<SweepFn>(&sweep_avx512<kBricks, kEnergy>, &sweep_avx2<kBricks, kEnergy>,
                                 &sweep_generic<kBricks, kEnergy>);
}

}  // namespace

void lattice_soa_symplectic_euler(const LatticeSoA& L, const SoAState& s, double dt) {
  const bool e = s.energy != nullptr;
  const SweepFn kernel = L.bricks
                             ? (e ? sweep_kernel<true, true>() : sweep_kernel<true, false>())
                             : (e ? sweep_kernel<false, true>() : sweep_kernel<false, false>());
  for_thread_ranges((L.n + 7) / 8 * 8, L.span, kLatticeBlock,
                    [&](int a, int b) { kernel(L, s, dt, a, b); });
}

}  // namespace mssfem::mss
