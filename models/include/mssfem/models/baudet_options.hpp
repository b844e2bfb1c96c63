#pragma once
// The options of Baudet's brick (models/src/baudet.cpp), which mss-mc's Baudet base reads too.
#include "mssfem/models/model_options.hpp"

namespace mssfem::models {

/// "corrective" (key "Corrective rule"): the corrective-force rule, mss::kCorrectiveRules.
const ModelOption& corrective_option();
/// "negative-stiffness" (key "Negative stiffness"): what to do with an eq. (10) spring of
/// stiffness <= 0 (a nu below the brick's aspect-ratio limit), mss::kNegativeStiffness.
const ModelOption& negative_stiffness_option();

}  // namespace mssfem::models
