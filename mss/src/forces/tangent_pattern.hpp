#pragma once
// Scatter schedules (deterministic parallel scatters of springs' and elements' shares into
// per-node sums: the corrective forces, the tangent) and the tangent's block pattern
// (MassSpringModel::Pattern), shared by force_model.cpp and tangent_assembly.cpp.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

/// A fixed order of the items (springs or elements) of a scatter, in groups whose writes are
/// disjoint within a phase: phases run one after the other, the groups of a phase in parallel,
/// the items of a group in order.
struct ScatterSchedule {
  std::vector<int> phase_ptr;  // #phases + 1 into the groups
  std::vector<int> group_ptr;  // #groups + 1 into order
  std::vector<int> order;      // item indices
};

namespace scatter {

// Phases with fewer items than this are scattered on one thread (forking costs more): the
// default suits the tangent's blocks; the corrective forces pass a smaller one.
inline constexpr int kMinParallelItems = 2048;
inline constexpr int kSlabs = 16;  // fixed, so the order of the sums does not depend on the threads

/// Groups of items whose writes are disjoint within a phase (items of one group in ascending
/// order): phase 0, the items inside each node range s (group s); phase 1, those spanning ranges
/// s and s + 1 for even s; phase 2, for odd s; phase 3, every other item (one group, spanning
/// three or more ranges: only on meshes numbered without locality).
template <class NodesOf>
ScatterSchedule schedule_items(int num_nodes, int num_items, int nodes_per_item, NodesOf&& node) {
  constexpr int P = kSlabs, even = P / 2, odd = (P - 1) / 2;
  ScatterSchedule c;
  c.phase_ptr = {0, P, P + even, P + even + odd, P + even + odd + 1};
  const int groups = c.phase_ptr.back();
  std::vector<int> group(static_cast<size_t>(num_items));
  c.group_ptr.assign(static_cast<size_t>(groups) + 1, 0);
  for (int i = 0; i < num_items; ++i) {
    int lo = P, hi = -1;
    for (int a = 0; a < nodes_per_item; ++a) {
      const int sl = static_cast<int>(static_cast<long long>(node(i, a)) * P / num_nodes);
      lo = std::min(lo, sl);
      hi = std::max(hi, sl);
    }
    const int g = lo == hi      ? lo
                  : hi > lo + 1 ? groups - 1
                  : lo % 2 == 0 ? P + lo / 2
                                : P + even + lo / 2;
    group[static_cast<size_t>(i)] = g;
    ++c.group_ptr[static_cast<size_t>(g) + 1];
  }
  for (int g = 0; g < groups; ++g)
    c.group_ptr[static_cast<size_t>(g) + 1] += c.group_ptr[static_cast<size_t>(g)];
  c.order.resize(static_cast<size_t>(num_items));
  std::vector<int> next(c.group_ptr.begin(), c.group_ptr.end() - 1);
  for (int i = 0; i < num_items; ++i)
    c.order[static_cast<size_t>(next[static_cast<size_t>(group[static_cast<size_t>(i)])]++)] = i;
  return c;
}

/// Runs body(item) for every item, phase by phase, the groups of a phase on all threads (from
/// min_items items on). A SolverError of body (a collapsed element) is caught inside the
/// parallel loop and rethrown after its phase, the lowest failing item's.
template <class Body>
void for_each_scheduled(const ScatterSchedule& c, Body&& body, int min_items = kMinParallelItems) {
  for (size_t ph = 0; ph + 1 < c.phase_ptr.size(); ++ph) {
    const int g0 = c.phase_ptr[ph], g1 = c.phase_ptr[ph + 1];
    const int items = c.group_ptr[static_cast<size_t>(g1)] - c.group_ptr[static_cast<size_t>(g0)];
    int failed = std::numeric_limits<int>::max();
    std::string why;
#pragma omp parallel for schedule(dynamic, 1) if (items >= min_items)
    for (int g = g0; g < g1; ++g)
      for (int i = c.group_ptr[static_cast<size_t>(g)]; i < c.group_ptr[static_cast<size_t>(g) + 1];
           ++i) {
        const int item = c.order[static_cast<size_t>(i)];
        try {
          body(item);
        } catch (const SolverError& err) {
#pragma omp critical(mssfem_scatter_error)
          if (item < failed) {
            failed = item;
            why = err.what();
          }
        }
      }
    if (failed != std::numeric_limits<int>::max()) throw SolverError(why);
  }
}

}  // namespace scatter

/// The block pattern of the tangent (3 x 3 blocks per coupled node pair, all diagonal blocks),
/// without values (assemble() fills them into its matrix), per spring / element node pair where its
/// block sits (rows 3a..3a+2 of a block are consecutive in each of its three columns), and the
/// schedules of the scatter.
struct MassSpringModel::Pattern {
  Eigen::Index size = 0;
  std::vector<int> outer, inner;  // compressed columns
  // Block (a, b) of node pair (p_a, p_b), column c, starts at outer[3 p_b + c] + 3 pos: pos is
  // p_a's rank among the nodes coupled to p_b (16-bit: 2 bytes instead of 24 per block).
  std::vector<std::uint16_t> spring_pos;  // S x (2 x 2 blocks)
  std::vector<std::uint16_t> elem_pos;    // E x (nc x nc blocks)
  ScatterSchedule spring_schedule, elem_schedule;
};

}  // namespace mssfem::mss
