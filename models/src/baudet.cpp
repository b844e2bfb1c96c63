// Registry entry: Baudet et al.'s mass-spring brick (model.md sections 4-6): 12 edge and 4
// inner-diagonal springs per brick (eq. 10) plus per-brick corrective forces.
#include "mssfem/models/baudet_options.hpp"
#include "spring_entry.hpp"

namespace mssfem::models {

const ModelOption& corrective_option() {
  static const ModelOption o =
      choice_option("corrective", "Corrective rule", "Baudet's corrective-force rule",
                    mss::kCorrectiveRules, mss::CorrectiveRule::deformation);
  return o;
}

const ModelOption& negative_stiffness_option() {
  static const ModelOption o = choice_option(
      "negative-stiffness", "Negative stiffness",
      "An eq. (10) spring of stiffness <= 0 (nu below the brick's aspect-ratio limit)",
      mss::kNegativeStiffness, mss::NegativeStiffness::reject);
  return o;
}

namespace {

mss::ModelOptions options(const ModelSettings& s) {
  mss::ModelOptions mo;
  mo.kind = mss::ModelKind::baudet;
  mo.rule = s.get<mss::CorrectiveRule>(corrective_option());
  mo.negative_stiffness = s.get<mss::NegativeStiffness>(negative_stiffness_option());
  return mo;
}

}  // namespace

ModelEntry baudet() {
  ModelEntry e = detail::spring_model_entry("baudet", options);
  e.box_bricks_only = true;
  e.description =
      "Baudet MSS: 12 edge + 4 inner-diagonal springs per brick from E, nu (eq. 10) and "
      "corrective forces";
  e.options = {corrective_option(), negative_stiffness_option()};
  return e;
}

}  // namespace mssfem::models
