// Registry entry: Van Gelder's spring baseline in 3D (model.md section 2): each brick split
// into tetrahedra, k_c = E sum_T V_T / c^2 over the tetrahedra sharing edge c.
#include "spring_entry.hpp"

namespace mssfem::models {

ModelEntry vangelder() {
  ModelEntry e = detail::spring_model_entry("vangelder", mss::ModelKind::vangelder);
  e.description = "Van Gelder MSS: springs on the edges of 6 (or 5) tetrahedra per brick";
  return e;
}

}  // namespace mssfem::models
