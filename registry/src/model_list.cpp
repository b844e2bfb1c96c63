// The built-in models, in the order the studies run them and the figures list them. A new model
// is a source file defining `models::ModelEntry <name>()` (models/src/ without deal.II) plus its
// declaration and its place in this list.
#include "mssfem/registry/model_list.hpp"

#include <algorithm>

#include "mssfem/mesh/error.hpp"

namespace mssfem::models {
ModelEntry baudet();          // models/src/baudet.cpp
ModelEntry vangelder();       // models/src/vangelder.cpp
ModelEntry fem_q1();          // registry/src/fem_models.cpp
ModelEntry fem_q2();          // registry/src/fem_models.cpp
ModelEntry fem_q1i();         // models/src/fem_bricks.cpp
ModelEntry fem_q1_bbar();     // models/src/fem_bricks.cpp
ModelEntry fem_q1_svk();      // models/src/brick_svk.cpp
ModelEntry springs_volume();  // models/src/springs_volume_entry.cpp
ModelEntry springs_fitted();  // models/src/springs_fitted.cpp
ModelEntry mss_mc();          // models/src/mss_mc_entry.cpp
}  // namespace mssfem::models

namespace mssfem::registry {

models::Registry& model_registry() {
  static models::Registry registry = [] {
    models::Registry r;
    for (auto* entry :
         {&models::baudet, &models::vangelder, &models::springs_volume, &models::springs_fitted,
          &models::mss_mc, &models::fem_q1, &models::fem_q1_bbar, &models::fem_q1i, &models::fem_q2,
          &models::fem_q1_svk})
      r.add(entry());
    return r;
  }();
  return registry;
}

std::string models_table() {
  size_t width = 0;
  for (const auto& e : model_registry().entries()) width = std::max(width, e.name.size() + 2);
  std::string out;
  for (const auto& e : model_registry().entries()) {
    std::string line = e.name;
    line.resize(width, ' ');
    line += e.description;
    for (const auto& opt : e.options) line += " [--" + opt.name + "]";
    if (!e.geometrically_nonlinear) line += " [small strain]";
    if (e.box_bricks_only) line += " [box bricks only]";
    out += line + "\n";
  }
  return out;
}

void check_models(const std::vector<std::string>& names, const std::string& what) {
  for (const auto& n : names)
    if (!model_registry().contains(n)) {
      std::string all;
      for (const auto& r : model_registry().names()) all += (all.empty() ? "" : ", ") + r;
      throw InputError(what + " '" + n + "' is not a registered model (registered: " + all + ")");
    }
}

}  // namespace mssfem::registry
