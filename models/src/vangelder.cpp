// Registry entry: Van Gelder's spring baseline in 3D (model.md section 2): each brick split
// into tetrahedra, k_c = E sum_T V_T / c^2 over the tetrahedra sharing edge c.
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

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
  ModelEntry e;
  e.name = "vangelder";
  e.description = "Van Gelder MSS: springs on the edges of 6 (or 5) tetrahedra per brick";
  e.options = {tets_option()};
  e.make = [](const mesh::Problem& p, const ModelSettings& s) -> std::unique_ptr<mss::ForceModel> {
    return mss::make_model(p.mesh, p.material, options(s));
  };
  e.brick_model = [](const mesh::Problem& p, const mesh::HexMesh& bricks, const ModelSettings& s) {
    return mss::make_brick_model(bricks, p.material, options(s));
  };
  return e;
}

}  // namespace mssfem::models
