// Registry entries of the element-local 8-node brick formulations (brick_fem.hpp).
#include "mssfem/models/brick_fem.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {
namespace {

ModelEntry linear_brick(BrickFormulation f, std::string name, std::string description) {
  ModelEntry e;
  e.name = std::move(name);
  e.description = std::move(description);
  e.geometrically_nonlinear = false;
  e.passes_patch_test = true;
  e.masses = {MassKind::lumped, MassKind::consistent};  // trilinear displacements: Q1 mass
  e.make = [f](const mesh::Problem& p, const ModelSettings&) {
    return make_brick_fem_model(p.mesh, p.material, f);
  };
  return e;
}

}  // namespace

ModelEntry fem_q1i() {
  return linear_brick(BrickFormulation::q1i, "fem-q1i",
                      "Q1 with Wilson's incompatible modes and Taylor's correction, condensed "
                      "per brick (C3D8I)");
}

ModelEntry fem_q1_bbar() {
  return linear_brick(BrickFormulation::q1_bbar, "fem-q1-bbar",
                      "Q1 with the B-bar mean-dilatation volumetric strain (Hughes 1980)");
}

}  // namespace mssfem::models
