// The shared part of the Baudet and Van Gelder registry entries (spring_entry.hpp).
#include "spring_entry.hpp"

namespace mssfem::models::detail {

mss::ModelOptions spring_model_options(mss::ModelKind kind, const ModelSettings& s) {
  mss::ModelOptions mo;
  mo.kind = kind;
  if (kind == mss::ModelKind::baudet) {
    mo.rule = s.rule;
    mo.negative_stiffness = s.negative_stiffness;
  } else {
    mo.tets_per_brick = s.tets_per_brick;
  }
  return mo;
}

ModelEntry spring_model_entry(const std::string& name, mss::ModelKind kind) {
  ModelEntry e;
  e.name = name;
  e.make = [kind](const mesh::Problem& p,
                  const ModelSettings& s) -> std::unique_ptr<mss::ForceModel> {
    return mss::make_model(p, spring_model_options(kind, s));
  };
  e.brick_model = [kind](const mesh::Problem& p, const mesh::HexMesh& bricks,
                         const ModelSettings& s) {
    return mss::make_brick_model(p, bricks, spring_model_options(kind, s));
  };
  return e;
}

}  // namespace mssfem::models::detail
