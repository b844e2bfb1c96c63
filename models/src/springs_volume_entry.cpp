// Registry entry: the springs-volume brick (mss/include/mssfem/mss/forces/springs_volume.hpp): 28
// springs per brick plus a volume energy, exactly isotropic at small strain, conservative.
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/forces/springs_volume.hpp"

namespace mssfem::models {

ModelEntry springs_volume() {
  ModelEntry e;
  e.name = "springs-volume";
  e.box_bricks_only = true;
  e.description =
      "28 springs per brick + volume energy kappa_v V0 (J-1)^2/2: isotropic E, nu, G, "
      "conservative";
  e.make = [](const mesh::Problem& p, const ModelSettings&) {
    return mss::make_springs_volume_model(p.mesh, p.material);
  };
  return e;
}

}  // namespace mssfem::models
