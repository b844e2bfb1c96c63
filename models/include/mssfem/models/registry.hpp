#pragma once
// One registry of models: every discrete model the harness compares (mass-spring systems and
// 8-node brick finite elements alike) is a name, a one-line description, the options it reads
// and a factory. The command line (`--model`, `mssfem models`), the parameter files, the studies
// and the figures' legends all read it; a study loops over entries and never branches on a name.
// The built-in list, in the order studies run and legends show them, is
// registry/src/model_list.cpp (registry::model_registry()): each entry is a function
// `models::ModelEntry <name>()` defined in its own source file (models/src/ for models without
// deal.II, registry/src/fem_models.cpp for the deal.II ones).
//
// Sign convention of the models an entry builds: mss::ForceModel (force_model.hpp) —
// forces(x) = -dW/dx (+ non-conservative parts), tangent(x) = -d forces/dx, equilibrium
// forces(x) + f_ext = 0.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "mssfem/mesh/choices.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/model_options.hpp"
#include "mssfem/mss/dynamics/dynamics.hpp"
#include "mssfem/mss/forces/brick_kernels.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/forces/springs.hpp"
#include "mssfem/mss/solvers/static_solver.hpp"

namespace mssfem::models {

/// A static solve's result: #N by 3 nodal displacements (metres) and what the solver reports
/// (recorded in the study's JSON).
struct StaticRun {
  Eigen::MatrixX3d u;
  nlohmann::json info = nlohmann::json::object();
};

/// The mass matrix of a modal analysis: the model's lumped point masses (every model built by
/// make()), or the consistent mass of its displacement interpolation (finite elements).
enum class MassKind { lumped, consistent };
inline constexpr Choice<MassKind> kMassKindChoices[] = {
    {MassKind::lumped, "lumped", "the model's point masses (every model built by make())"},
    {MassKind::consistent, "consistent",
     "the displacement interpolation's mass (finite elements)"}};
inline constexpr Choices<MassKind> kMassKinds{"mass", kMassKindChoices};
std::string to_string(MassKind m);  ///< kMassKinds.name(m)

/// A model's lowest natural modes about rest: K phi = omega^2 M phi with the problem's
/// Dirichlet DOFs held at zero.
struct ModalRun {
  Eigen::VectorXd frequency_hz;  ///< #k ascending, Hz
  Eigen::MatrixXd shapes;        ///< 3N by #k at the mesh nodes (flat, node-major), M-normalised
  nlohmann::json info = nlohmann::json::object();  ///< solver, DOFs, antisymmetry of K
};

/// A transient run: released from rest at the rest configuration, the problem's body loads
/// (gravity, body force) applied at t = 0 and held, Dirichlet sets held at zero; the model in
/// its linear response (mss::LinearizedModel).
struct TransientRequest {
  MassKind mass = MassKind::lumped;
  mss::Integrator integrator = mss::Integrator::newmark;
  double dt = 0;           ///< s; 0: 0.9 of the stable step (velocity Verlet only)
  double duration = 0;     ///< s, > 0
  std::vector<int> nodes;  ///< mesh nodes whose displacement history is recorded
};
struct TransientRun {
  Eigen::VectorXd time;    ///< #R recorded times, s, t = 0 first (every step)
  Eigen::MatrixXd u;       ///< #R by 3 x nodes: (u_x, u_y, u_z) of each requested node, m
  Eigen::VectorXd energy;  ///< #R total energy 1/2 v'Mv + W - f.u, J
  Eigen::VectorXd strain;  ///< #R strain energy W, J
  double dt = 0;           ///< the step used, s
  nlohmann::json info = nlohmann::json::object();
};

struct ModelEntry {
  std::string name;         ///< e.g. "baudet": the --model value and the figures' legend
  std::string description;  ///< one line, shown by `mssfem models`
  /// Its own options (model_options.hpp): the command line, the parameter files, Python and the
  /// records take them from here. Several entries may declare the same option (the same
  /// declaration, e.g. Baudet's corrective rule, which mss-mc's Baudet base reads too).
  std::vector<ModelOption> options;
  /// False for small-strain models (linear FEM): the large-load variant skips them.
  bool geometrically_nonlinear = true;
  /// True for models built on axis-aligned box bricks only (the Baudet brick and the spring
  /// bricks calibrated on box sizes): they refuse general (mapped, distorted) meshes.
  bool box_bricks_only = false;
  /// True for the finite-element formulations, which must pass the patch test (reproduce a
  /// homogeneous strain exactly on any patch): the verification study marks them pass/fail.
  bool passes_patch_test = false;
  /// Builds the model on the problem's mesh and material (empty for models solved elsewhere,
  /// e.g. by deal.II). Throws InputError for a mesh or material it cannot take.
  std::function<std::unique_ptr<mss::ForceModel>(const mesh::Problem&, const ModelSettings&)> make;
  /// Refuses (InputError) a problem or settings the model cannot take, before any study work
  /// (a reference solve can take minutes). Empty: make() and discard the model, or nothing for a
  /// model without make.
  std::function<void(const mesh::Problem&, const ModelSettings&)> validate;
  /// Static equilibrium under the problem's loads and Dirichlet sets in `load_steps` equal
  /// steps. Empty: make() then solve_with_force_model().
  std::function<StaticRun(const mesh::Problem&, const ModelSettings&, int load_steps)> solve;
  /// The model brick by brick (mss/brick_kernels.hpp) on `bricks`, a subset of the problem's
  /// bricks over all of its nodes, for solvers that assemble per brick (mssfem::distributed):
  /// set for the spring models whose every force lives inside one brick (Baudet, Van Gelder).
  /// Empty: the model has no per-brick form.
  std::function<mss::BrickModel(const mesh::Problem&, const mesh::HexMesh& bricks,
                                const ModelSettings&)>
      brick_model;
  /// The mass matrices its modal analysis offers, in the order the modal study lists them.
  std::vector<MassKind> masses = {MassKind::lumped};
  /// The `modes` lowest modes with the given mass. Empty: make() + mss::modal_analysis with the
  /// model's lumped masses, or (consistent) the Q1 consistent mass of its bricks.
  std::function<ModalRun(const mesh::Problem&, const ModelSettings&, MassKind, int modes)> modal;
  /// A transient run. Empty: make() + mss::simulate of its linearisation (lumped mass only).
  std::function<TransientRun(const mesh::Problem&, const ModelSettings&, const TransientRequest&)>
      transient;
};

/// Whether the entry takes the mesh: every model takes box meshes, box_bricks_only ones no other.
bool accepts(const ModelEntry& entry, const mesh::HexMesh& mesh);

/// Throws InputError "model '<name>' takes axis-aligned box bricks only; brick b ..." unless
/// accepts(entry, mesh).
void require_accepts(const ModelEntry& entry, const mesh::HexMesh& mesh);

/// The displacements of an mss::solve_static result and its solver report.
StaticRun static_run(const mss::StaticResult& result, int load_steps);

/// Static equilibrium of a ForceModel under the problem's Q1-consistent nodal loads and
/// Dirichlet sets (mss::solve_static with default options and `load_steps` steps).
StaticRun solve_with_force_model(mss::ForceModel& model, const mesh::Problem& problem,
                                 int load_steps);

/// Modes of a built force model: mss::modal_analysis with its lumped masses, or (consistent)
/// the Q1 consistent mass of the problem's bricks; the Dirichlet DOFs of the problem fixed.
ModalRun modal_of_force_model(const mss::ForceModel& model, const mesh::Problem& problem,
                              MassKind mass, int modes);

/// A transient run of a built force model: mss::simulate of mss::LinearizedModel(model) with
/// its lumped masses. Throws InputError for a consistent-mass request, duration <= 0, a node
/// out of range, or what mss::simulate refuses.
TransientRun transient_of_force_model(const mss::ForceModel& model, const mesh::Problem& problem,
                                      const TransientRequest& request);

/// An ordered list of entries, names unique.
class Registry {
 public:
  /// Throws std::invalid_argument for an empty or duplicate name, an entry with neither make
  /// nor solve, or an option declared differently by another entry (same name, other key,
  /// kind, keywords, range or default).
  void add(ModelEntry entry);
  /// Every option of every entry, once each, in the order of first declaration.
  const std::vector<ModelOption>& options() const { return options_; }
  /// The option of that name (the command-line flag without "--"), or null.
  const ModelOption* option(const std::string& name) const;
  /// Throws InputError naming the model and listing the registered names.
  const ModelEntry& at(const std::string& name) const;
  bool contains(const std::string& name) const;
  const std::vector<ModelEntry>& entries() const { return entries_; }
  std::vector<std::string> names() const;
  /// The named model's ForceModel on the problem (require_accepts, then make). Throws InputError
  /// for a model without a factory (solved elsewhere, e.g. by deal.II) or a mesh it refuses.
  std::unique_ptr<mss::ForceModel> build(const std::string& name, const mesh::Problem& problem,
                                         const ModelSettings& settings) const;
  /// Whether the named model takes the problem: require_accepts, then entry.validate (or make,
  /// discarded). Throws InputError naming the model and the limit. Studies call it for every
  /// model and resolution before their reference.
  void validate(const std::string& name, const mesh::Problem& problem,
                const ModelSettings& settings) const;
  /// Static solve of the named model (entry.solve, or make + solve_with_force_model), after
  /// require_accepts.
  StaticRun solve(const std::string& name, const mesh::Problem& problem,
                  const ModelSettings& settings, int load_steps) const;
  /// The linear (infinitesimal) response of the named model: make + mss::solve_linear_response
  /// about the rest configuration, or entry.solve for models solved elsewhere (deal.II, linear).
  /// After require_accepts.
  StaticRun solve_linear(const std::string& name, const mesh::Problem& problem,
                         const ModelSettings& settings) const;
  /// The named model's `modes` lowest natural modes (entry.modal, or make + mss::modal_analysis)
  /// after require_accepts. Throws InputError for a mass kind the entry does not offer,
  /// rho <= 0, or more modes than free DOFs.
  ModalRun modal(const std::string& name, const mesh::Problem& problem,
                 const ModelSettings& settings, MassKind mass, int modes) const;
  /// The named model's transient run (entry.transient, or make + transient_of_force_model)
  /// after require_accepts. Throws InputError for a mass kind the entry does not offer.
  TransientRun transient(const std::string& name, const mesh::Problem& problem,
                         const ModelSettings& settings, const TransientRequest& request) const;

 private:
  std::vector<ModelEntry> entries_;
  std::vector<ModelOption> options_;
};

}  // namespace mssfem::models
