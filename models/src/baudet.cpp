// Registry entry: Baudet et al.'s mass-spring brick (model.md sections 4-6): 12 edge and 4
// inner-diagonal springs per brick (eq. 10) plus per-brick corrective forces.
#include "mssfem/models/baudet_options.hpp"
#include "mssfem/models/registry.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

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
  ModelEntry e;
  e.name = "baudet";
  e.box_bricks_only = true;
  e.description =
      "Baudet MSS: 12 edge + 4 inner-diagonal springs per brick from E, nu (eq. 10) and "
      "corrective forces";
  e.options = {corrective_option(), negative_stiffness_option()};
  e.make = [](const mesh::Problem& p, const ModelSettings& s) -> std::unique_ptr<mss::ForceModel> {
    return mss::make_model(p.mesh, p.material, options(s));
  };
  e.brick_model = [](const mesh::Problem& p, const mesh::HexMesh& bricks, const ModelSettings& s) {
    mss::ModelOptions mo = options(s);
    if (mo.rule == mss::CorrectiveRule::applied)  // as mss::solve_static(Problem)
      mo.applied_face_forces = mss::applied_face_forces(bricks, mesh::consistent_nodal_loads(p));
    return mss::make_brick_model(bricks, p.material, mo);
  };
  // The `applied` rule reads the problem's loads, which mss::solve_static(Problem) sets up.
  e.solve = [](const mesh::Problem& p, const ModelSettings& s, int load_steps) {
    mss::StaticOptions so;
    so.load_steps = load_steps;
    return static_run(mss::solve_static(p, options(s), so), load_steps);
  };
  return e;
}

}  // namespace mssfem::models
