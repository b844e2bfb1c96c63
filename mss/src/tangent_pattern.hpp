#pragma once
// The tangent's block pattern and scatter schedules (MassSpringModel::Pattern), shared by
// force_model.cpp (which owns it) and tangent_assembly.cpp (which builds and uses it).
#include <cstdint>
#include <vector>

#include "mssfem/mss/force_model.hpp"

namespace mssfem::mss {

/// A fixed order of the items (springs or elements) of a scatter, in groups whose writes are
/// disjoint within a phase: phases run one after the other, the groups of a phase in parallel,
/// the items of a group in order (tangent_assembly.cpp).
struct ScatterSchedule {
  std::vector<int> phase_ptr;  // #phases + 1 into the groups
  std::vector<int> group_ptr;  // #groups + 1 into order
  std::vector<int> order;      // item indices
};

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
