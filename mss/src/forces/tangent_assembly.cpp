// Tangent and Hessian assembly of MassSpringModel: a block pattern built once, and blocks
// scattered on all OpenMP threads by a fixed schedule (ScatterSchedule): the nodes are cut in
// kSlabs ranges, and an item (spring, element) inside one range writes only that range's
// columns. Each entry's blocks are added in one order for every thread count.
#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <mutex>
#include <string>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/brick_kernels.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "forces/tangent_pattern.hpp"

namespace mssfem::mss {
namespace {

constexpr long long kMinParallelEntries = 1 << 17;  // the pattern copy and zero fill

}  // namespace

const MassSpringModel::Pattern& MassSpringModel::pattern(bool with_corrective) const {
  std::lock_guard<std::mutex> lock(pattern_mutex_);
  auto& slot = pattern_[with_corrective ? 1 : 0];
  if (slot) return *slot;
  const int n = num_nodes(), S = springs_.num_springs();
  const bool corr = with_corrective && corrective_;
  std::vector<std::vector<int>> rows(static_cast<size_t>(n));  // column node -> row nodes
  for (int i = 0; i < n; ++i) rows[static_cast<size_t>(i)].push_back(i);
  for (int s = 0; s < S; ++s) {
    const int p = springs_.nodes(s, 0), q = springs_.nodes(s, 1);
    rows[static_cast<size_t>(p)].push_back(q);
    rows[static_cast<size_t>(q)].push_back(p);
  }
  const int ne = corr ? corrective_->num_elements() : 0, nc = corr ? corrective_->num_corners() : 0;
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < nc; ++a)
      for (int b = 0; b < nc; ++b)
        rows[static_cast<size_t>(corrective_->corners(e, b))].push_back(corrective_->corners(e, a));
#pragma omp parallel for schedule(dynamic, 4096)
  for (int i = 0; i < n; ++i) {
    auto& r = rows[static_cast<size_t>(i)];
    std::sort(r.begin(), r.end());
    r.erase(std::unique(r.begin(), r.end()), r.end());
  }
  auto pat = std::make_unique<Pattern>();
  std::vector<long long> colstart(static_cast<size_t>(3 * n) + 1, 0);
  for (int b = 0; b < n; ++b)
    for (int c = 0; c < 3; ++c)
      colstart[static_cast<size_t>(3 * b + c) + 1] =
          colstart[static_cast<size_t>(3 * b + c)] +
          3 * static_cast<long long>(rows[static_cast<size_t>(b)].size());
  const long long nnz = colstart.back();
  if (nnz > std::numeric_limits<int>::max()) {
    throw InputError("MassSpringModel: the tangent would have " + std::to_string(nnz) +
                     " nonzeros, above the 32-bit sparse index limit " +
                     std::to_string(std::numeric_limits<int>::max()) + "; use a coarser mesh");
  }
  pat->size = 3 * static_cast<Eigen::Index>(n);
  pat->outer.resize(static_cast<size_t>(3 * n) + 1);
  pat->inner.resize(static_cast<size_t>(nnz));
  for (int j = 0; j <= 3 * n; ++j)
    pat->outer[static_cast<size_t>(j)] = static_cast<int>(colstart[static_cast<size_t>(j)]);
#pragma omp parallel for schedule(dynamic, 4096)
  for (int b = 0; b < n; ++b)
    for (int c = 0; c < 3; ++c) {
      long long k = colstart[static_cast<size_t>(3 * b + c)];
      for (int a : rows[static_cast<size_t>(b)])
        for (int r = 0; r < 3; ++r) pat->inner[static_cast<size_t>(k++)] = 3 * a + r;
    }
  const auto block_pos = [&](int a, int b) {
    const auto& r = rows[static_cast<size_t>(b)];
    return static_cast<std::uint16_t>(std::lower_bound(r.begin(), r.end(), a) - r.begin());
  };
  for (const auto& r : rows)
    if (r.size() > std::numeric_limits<std::uint16_t>::max())
      throw InputError("MassSpringModel: a node is coupled to " + std::to_string(r.size()) +
                       " nodes, above the 65535 this assembly supports");
  pat->spring_pos.resize(static_cast<size_t>(S) * 4);
#pragma omp parallel for schedule(static)
  for (int s = 0; s < S; ++s) {
    const int nd[2] = {springs_.nodes(s, 0), springs_.nodes(s, 1)};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b)
        pat->spring_pos[static_cast<size_t>(s) * 4 + static_cast<size_t>(2 * a + b)] =
            block_pos(nd[a], nd[b]);
  }
  pat->elem_pos.resize(static_cast<size_t>(ne) * static_cast<size_t>(nc * nc));
#pragma omp parallel for schedule(static)
  for (int e = 0; e < ne; ++e)
    for (int a = 0; a < nc; ++a)
      for (int b = 0; b < nc; ++b)
        pat->elem_pos[static_cast<size_t>(e) * static_cast<size_t>(nc * nc) +
                      static_cast<size_t>(a * nc + b)] =
            block_pos(corrective_->corners(e, a), corrective_->corners(e, b));
  pat->spring_schedule =
      scatter::schedule_items(n, S, 2, [&](int s, int a) { return springs_.nodes(s, a); });
  if (corr) pat->elem_schedule = *corrective_schedule_;
  slot = std::move(pat);
  return *slot;
}

void MassSpringModel::assemble(const Eigen::VectorXd& x, bool with_corrective,
                               SparseMatrix& K) const {
  check(x);
  const Pattern& pat = pattern(with_corrective);
  const long long nnz = static_cast<long long>(pat.inner.size());
  // Same dimensions and count: K is refilled in place (resize keeps the allocations).
  if (K.rows() != pat.size || K.cols() != pat.size || K.nonZeros() != nnz || !K.isCompressed()) {
    K.resize(pat.size, pat.size);
    K.makeCompressed();
    K.resizeNonZeros(static_cast<Eigen::Index>(nnz));
  }
  int* ko = K.outerIndexPtr();
  int* ki = K.innerIndexPtr();
  double* val = K.valuePtr();
  std::copy(pat.outer.begin(), pat.outer.end(), ko);
#pragma omp parallel for schedule(static) if (nnz > kMinParallelEntries)
  for (long long t = 0; t < nnz; ++t) {
    ki[t] = pat.inner[static_cast<size_t>(t)];
    val[t] = 0.0;
  }
  const int* outer = ko;
  scatter::for_each_scheduled(pat.spring_schedule, [&](int s) {
    const int nd[2] = {springs_.nodes(s, 0), springs_.nodes(s, 1)};
    const Eigen::Vector3d d = x.segment<3>(3 * nd[1]) - x.segment<3>(3 * nd[0]);
    if (!(d.norm() > 0)) return;
    const Eigen::Matrix3d Ks = spring_hessian_block(d, springs_.k(s), springs_.rest_length(s));
    const std::uint16_t* pos = &pat.spring_pos[static_cast<size_t>(s) * 4];
    for (int ab = 0; ab < 4; ++ab) {
      const double sg = (ab == 0 || ab == 3) ? 1.0 : -1.0;  // K_pp = K_qq = Ks, K_pq = -Ks
      const int col0 = 3 * nd[ab & 1];
      for (int c = 0; c < 3; ++c) {
        double* v = val + outer[col0 + c] + 3 * pos[ab];
        for (int r = 0; r < 3; ++r) v[r] += sg * Ks(r, c);
      }
    }
  });
  if (with_corrective && corrective_) {
    const CorrectiveSet& cs = *corrective_;
    const int nc = cs.num_corners();
    scatter::for_each_scheduled(pat.elem_schedule, [&](int e) {
      const Eigen::Matrix<double, 24, 24> J = element_corrective_jacobian(cs, e, x, load_scale_);
      const std::uint16_t* pos =
          &pat.elem_pos[static_cast<size_t>(e) * static_cast<size_t>(nc * nc)];
      for (int a = 0; a < nc; ++a)
        for (int b = 0; b < nc; ++b) {
          const int col0 = 3 * cs.corners(e, b);
          for (int c = 0; c < 3; ++c) {
            double* v = val + outer[col0 + c] + 3 * pos[a * nc + b];
            for (int r = 0; r < 3; ++r) v[r] -= J(3 * a + r, 3 * b + c);  // K = -df/dx
          }
        }
    });
  }
}

}  // namespace mssfem::mss
