// Registry entry: mss-mc, the mode-corrected spring brick (mode_corrected.hpp): a spring brick
// plus a corotational per-brick correction to the incompatible-mode brick's stiffness.
#include "mssfem/models/baudet_options.hpp"
#include "mssfem/models/mode_corrected.hpp"
#include "mssfem/models/registry.hpp"

namespace mssfem::models {
namespace {

const ModelOption& mc_base_option() {
  static const ModelOption o =
      choice_option("mc-base", "Mss-mc base",
                    "The spring brick mss-mc corrects (baudet: with the corrective rule)", kMcBases,
                    McBase::springs_volume);
  return o;
}

}  // namespace

ModelEntry mss_mc() {
  ModelEntry e;
  e.name = "mss-mc";
  e.box_bricks_only = true;
  e.description =
      "springs-volume brick + corotational correction to the incompatible-mode brick "
      "(K_q1i - K_springs)";
  e.options = {mc_base_option(), corrective_option(), negative_stiffness_option()};
  e.make = [](const mesh::Problem& p, const ModelSettings& s) {
    ModeCorrectedOptions o;
    o.base = s.get<McBase>(mc_base_option());
    o.rule = s.get<mss::CorrectiveRule>(corrective_option());
    o.negative_stiffness = s.get<mss::NegativeStiffness>(negative_stiffness_option());
    return make_mode_corrected_model(p.mesh, p.material, o);
  };
  return e;
}

}  // namespace mssfem::models
