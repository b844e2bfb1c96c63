// The shared part of the Baudet and Van Gelder registry entries (spring_entry.hpp).
#include "spring_entry.hpp"

#include <utility>

namespace mssfem::models::detail {

ModelEntry spring_model_entry(const std::string& name, SpringOptions options) {
  ModelEntry e;
  e.name = name;
  e.make = [options](const mesh::Problem& p,
                     const ModelSettings& s) -> std::unique_ptr<mss::ForceModel> {
    return mss::make_model(p, options(s));
  };
  e.brick_model = [options = std::move(options)](
                      const mesh::Problem& p, const mesh::HexMesh& bricks, const ModelSettings& s) {
    return mss::make_brick_model(p, bricks, options(s));
  };
  return e;
}

}  // namespace mssfem::models::detail
