#pragma once
// The tangent's block pattern and scatter colourings (MassSpringModel::Pattern), shared by
// force_model.cpp (which owns it) and tangent_assembly.cpp (which builds and uses it).
#include <cstdint>
#include <vector>

#include "mssfem/mss/force_model.hpp"

namespace mssfem::mss {

/// Items (springs or elements) of one colour share no node: greedy colouring in item order, at
/// most 64 colours (one bit per colour and node). ptr has #colours + 1 entries into order (the
/// items of each colour, ascending). A mesh needing more colours gets one colour holding every
/// item in order, scattered on one thread (`parallel` false).
struct Colouring {
  std::vector<int> ptr, order;
  bool parallel = true;
};

/// The block pattern of the tangent (3 x 3 blocks per coupled node pair, all diagonal blocks),
/// without values (allocated per assemble()), per spring / element node pair where its block
/// sits (rows 3a..3a+2 of a block are consecutive in each of its three columns), and the
/// colourings of the scatter.
struct MassSpringModel::Pattern {
  Eigen::Index size = 0;
  std::vector<int> outer, inner;  // compressed columns
  // Block (a, b) of node pair (p_a, p_b), column c, starts at outer[3 p_b + c] + 3 pos: pos is
  // p_a's rank among the nodes coupled to p_b (16-bit: 2 bytes instead of 24 per block).
  std::vector<std::uint16_t> spring_pos;  // S x (2 x 2 blocks)
  std::vector<std::uint16_t> elem_pos;    // E x (nc x nc blocks)
  Colouring spring_colours, elem_colours;
};

}  // namespace mssfem::mss
