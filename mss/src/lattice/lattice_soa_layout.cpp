// The lattice layout of ExplicitStepper (lattice_soa.hpp): mesh nodes to lattice points, springs
// to directions, bricks to their corner-0 points.
#include <algorithm>
#include <cmath>
#include <map>

#include "lattice/lattice_soa.hpp"
#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "lattice/node_lattice.hpp"

namespace mssfem::mss {

namespace {
constexpr int kAhead = 16;  // chunks of stiffnesses the kernel prefetches ahead (kb is padded)

bool nearly(double a, double b) {
  return std::abs(a - b) <= 1e-12 * std::max(std::abs(a), std::abs(b));
}
}  // namespace

std::unique_ptr<LatticeSoA> lattice_soa(const Eigen::VectorXd& rest, const SpringSet& springs,
                                        const CorrectiveSet* corrective, double load_scale) {
  const Eigen::Index nn = rest.size() / 3;
  if (nn < 2) return nullptr;
  NodeLattice g;
  try {
    g = node_lattice(unflatten(rest), "lattice_soa");
  } catch (const InputError&) {
    return nullptr;  // not a lattice, or too sparse a one
  }
  const long long ni = g.n(0), nj = g.n(1);
  auto L = std::make_unique<LatticeSoA>();
  L->n = static_cast<int>(g.node.size());
  L->point.resize(static_cast<size_t>(nn));
  for (Eigen::Index p = 0; p < nn; ++p) {
    const auto& q = g.index[static_cast<size_t>(p)];
    L->point[static_cast<size_t>(p)] = static_cast<int>(g.point(q[0], q[1], q[2]));
  }
  const auto ijk = [&](long long idx) {
    return std::array<long long, 3>{idx % ni, (idx / ni) % nj, idx / (ni * nj)};
  };

  // Springs: one direction per lattice offset, stiffnesses of a pair summed.
  std::map<long long, int> dir_of;
  std::vector<std::pair<int, int>> slot(static_cast<size_t>(springs.num_springs()));
  for (int s = 0; s < springs.num_springs(); ++s) {
    int p = L->point[static_cast<size_t>(springs.nodes(s, 0))];
    int q = L->point[static_cast<size_t>(springs.nodes(s, 1))];
    if (p > q) std::swap(p, q);
    const auto a = ijk(p), b = ijk(q);
    for (size_t c = 0; c < 3; ++c)
      if (std::abs(b[c] - a[c]) > 1) return nullptr;
    auto it = dir_of.find(q - p);
    if (it == dir_of.end()) {
      if (L->dirs == LatticeSprings::kMaxDirections) return nullptr;
      it = dir_of.emplace(q - p, L->dirs).first;
      L->off[static_cast<size_t>(L->dirs)] = q - p;
      L->L0[static_cast<size_t>(L->dirs)] = springs.rest_length(s);
      ++L->dirs;
    }
    const double L0 = L->L0[static_cast<size_t>(it->second)];
    if (std::abs(springs.rest_length(s) - L0) > 1e-12 * L0) return nullptr;
    slot[static_cast<size_t>(s)] = {it->second, p};
  }
  for (int d = 0; d < L->dirs; ++d) L->span = std::max(L->span, L->off[static_cast<size_t>(d)]);

  // Bricks: corner a at corner 0 + bit 0 of a along x, bit 1 along y, bit 2 along z.
  const bool with_bricks =
      corrective && corrective->num_elements() > 0 && corrective_law(corrective->rule).acts();
  if (with_bricks) {
    const CorrectiveSet& cs = *corrective;
    if (cs.dim != 3) return nullptr;
    if (cs.rule != CorrectiveRule::deformation && cs.rule != CorrectiveRule::trace &&
        cs.rule != CorrectiveRule::applied)
      return nullptr;
    L->bricks = true;
    L->rule = cs.rule;
    for (int a = 0; a < 8; ++a)
      L->corner[static_cast<size_t>(a)] =
          static_cast<int>((a & 1) + ((a >> 1) & 1) * ni + ((a >> 2) & 1) * ni * nj);
    L->span = std::max(L->span, L->corner[7]);
    const Eigen::Vector3d S = cs.sizes.row(0).transpose();
    for (int i = 0; i < 3; ++i) {
      L->inv_L[static_cast<size_t>(i)] = 1.0 / S(i);
      for (int j = 0; j < 3; ++j)
        L->c[static_cast<size_t>(i)][static_cast<size_t>(j)] = cs.c[0](i, j);
    }
    L->area = {S(1) * S(2), S(2) * S(0), S(0) * S(1)};
    L->inv_V = 1.0 / S.prod();
    L->lambda = cs.lambda;
    L->mu = cs.mu;
    L->load_scale = load_scale;
  }
  L->len = (L->n + 7) / 8 * 8 + (L->span + 7) / 8 * 8 + 8;
  if (with_bricks) {
    const CorrectiveSet& cs = *corrective;
    L->active.assign(static_cast<size_t>(L->len), 0.0);
    if (cs.rule == CorrectiveRule::applied)
      for (auto& A : L->applied) A.assign(static_cast<size_t>(L->len), 0.0);
    for (int e = 0; e < cs.num_elements(); ++e) {
      const int p0 = L->point[static_cast<size_t>(cs.corners(e, 0))];
      for (int a = 1; a < 8; ++a)
        if (L->point[static_cast<size_t>(cs.corners(e, a))] - p0 !=
            L->corner[static_cast<size_t>(a)])
          return nullptr;
      for (int i = 0; i < 3; ++i) {
        if (!nearly(cs.sizes(e, i), cs.sizes(0, i))) return nullptr;
        for (int j = 0; j < 3; ++j)
          if (!nearly(cs.c[static_cast<size_t>(e)](i, j), cs.c[0](i, j))) return nullptr;
      }
      double& w = L->active[static_cast<size_t>(p0)];
      if (w != 0) return nullptr;  // two bricks on one cell
      w = 1;
      if (cs.rule == CorrectiveRule::applied)
        for (int i = 0; i < 3; ++i)
          L->applied[static_cast<size_t>(i)][static_cast<size_t>(p0)] = cs.applied(e, i);
    }
  }

  L->live.assign(static_cast<size_t>(L->len / 8), 0);
  for (const int p : L->point) L->live[static_cast<size_t>(p / 8)] = 1;
  L->kb.assign(static_cast<size_t>(L->len + 8 * kAhead) * static_cast<size_t>(L->dirs), 0.0);
  for (int s = 0; s < springs.num_springs(); ++s) {
    const auto [d, p] = slot[static_cast<size_t>(s)];
    L->kb[(static_cast<size_t>(p / 8) * static_cast<size_t>(L->dirs) + static_cast<size_t>(d)) * 8 +
          static_cast<size_t>(p % 8)] += springs.k(s);
  }
  return L;
}

double lattice_soa_step_bytes(const LatticeSoA& L) {
  return (8.0 * L.dirs + 144.0 + (L.bricks ? 8.0 : 0.0)) * L.n;
}

}  // namespace mssfem::mss
