// Registry entry: Van Gelder's spring baseline in 3D (model.md section 2): each brick split
// into tetrahedra, k_c = E sum_T V_T / c^2 over the tetrahedra sharing edge c.
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/static_solver.hpp"

namespace mssfem::models {

ModelEntry vangelder() {
  ModelEntry e;
  e.name = "vangelder";
  e.description = "Van Gelder MSS: springs on the edges of 6 (or 5) tetrahedra per brick";
  e.make = [](const mesh::Problem& p, const ModelSettings& s) -> std::unique_ptr<mss::ForceModel> {
    mss::ModelOptions mo;
    mo.kind = mss::ModelKind::vangelder;
    mo.tets_per_brick = s.tets_per_brick;
    return mss::make_model(p.mesh, p.material, mo);
  };
  return e;
}

}  // namespace mssfem::models
