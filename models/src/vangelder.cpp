// Registry entry: Van Gelder's spring baseline in 3D (model.md section 2): each brick split
// into tetrahedra, k_c = E sum_T V_T / c^2 over the tetrahedra sharing edge c.
#include "spring_entry.hpp"

namespace mssfem::models {
namespace {

const ModelOption& tets_option() {
  static const ModelOption o =
      integer_option("tets-per-brick", "Tetrahedra per brick",
                     "Van Gelder: the tetrahedra each brick is split into (5 or 6)", 5, 6, 6);
  return o;
}

mss::ModelOptions options(const ModelSettings& s) {
  mss::ModelOptions mo;
  mo.kind = mss::ModelKind::vangelder;
  mo.tets_per_brick = static_cast<int>(s.integer(tets_option()));
  return mo;
}

}  // namespace

ModelEntry vangelder() {
  ModelEntry e = detail::spring_model_entry("vangelder", options);
  e.description = "Van Gelder MSS: springs on the edges of 6 (or 5) tetrahedra per brick";
  e.options = {tets_option()};
  return e;
}

}  // namespace mssfem::models
