// Registry entry: Baudet et al.'s mass-spring brick (model.md sections 4-6): 12 edge and 4
// inner-diagonal springs per brick (eq. 10) plus per-brick corrective forces.
#include "spring_entry.hpp"

namespace mssfem::models {

ModelEntry baudet() {
  ModelEntry e = detail::spring_model_entry("baudet", mss::ModelKind::baudet);
  e.box_bricks_only = true;
  e.description =
      "Baudet MSS: 12 edge + 4 inner-diagonal springs per brick from E, nu (eq. 10) and "
      "corrective forces";
  e.options = {"corrective"};
  return e;
}

}  // namespace mssfem::models
