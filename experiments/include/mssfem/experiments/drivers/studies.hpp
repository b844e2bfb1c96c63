#pragma once
// The studies of the paper (section 6, Table 1) and a user's own study from a parameter file.
// Each writes its CSV/JSON (and per-node CSV/VTU) results into CommonOptions::out.
#include <Eigen/Core>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "mssfem/experiments/results/results.hpp"
#include "mssfem/mesh/geometry.hpp"
#include "mssfem/mesh/problem.hpp"
#include "mssfem/models/model_options.hpp"
#include "mssfem/mss/forces/corrective_laws.hpp"

namespace mssfem::experiments {

/// Options shared by every study, typed (the command line, the parameter files and Python parse
/// them at the edge); unset values take the study's defaults.
struct CommonOptions {
  std::string out = "results";
  std::vector<std::string> models;  ///< registered model names; empty: all
  std::optional<double> E, nu;      ///< Pa, dimensionless
  /// The models' own options (--corrective, --mc-base, ...: the registry's declarations); an
  /// option not set is its declaration's default, or the parameter file's value.
  models::ModelSettings model_settings;
  /// The corrective rules the element studies compare (--corrective a,b,...; model.md section 4);
  /// empty: each study's own list. The other studies read the rule from model_settings.
  std::vector<mss::CorrectiveRule> rules;
  std::vector<mesh::Resolution> resolutions;  ///< structural studies
  bool quick = false;                         ///< reduced parameter sets (tests)
  bool all = false;                   ///< extended parameter sets that exceed reproduce's budget
  bool node_files = true;             ///< per-node CSV and VTU for the structural studies
  bool large_load = true;             ///< the large-load (nonlinear) variant of structural studies
  double reference_tolerance = 1e-3;  ///< converged-reference change, fraction of max |u|
  long long reference_max_dofs = 1500000;  ///< largest reference step attempted
  /// Structural studies and `run`: solve the models that have a per-brick form (Baudet, Van
  /// Gelder) on deal.II's distributed mesh over every MPI rank (mssfem::distributed); the
  /// reference and the other models run on each rank as without it.
  bool distributed = false;
  std::string parameter_file;  ///< `run`: the study's deal.II parameter file
};

void run_table1(const CommonOptions& o);
void run_tensile(const CommonOptions& o);
void run_shear_element(const CommonOptions& o);

/// The finite-strain reference of the large-load variants stops refining at this DOF count
/// (each level a Newton solve from the previous level's solution). The L-shape's re-entrant
/// edge needs 624k DOFs for 0.1 %, as the linear reference does: `--all` lifts the cap to
/// reference_max_dofs (about 15 more minutes on 2 cores).
inline constexpr long long kFiniteStrainMaxDofs = 150000;

/// A structural study: a problem per resolution, compared against one converged reference.
struct StructuralSpec {
  std::string name;  ///< output stem, e.g. "shear-beam"
  /// The problem at one resolution label ("2x2x6" for grids, "h=0.01" for brick sizes).
  std::function<mesh::Problem(const std::string& resolution)> build;
  std::vector<std::string> resolutions;  ///< coarsest first: the reference is built on it
  /// The coarse mesh the converged reference refines, if not resolutions.front() (a coarser
  /// one makes the reference's refinement sequence cheaper; same continuum problem).
  std::string reference_resolution;
  std::vector<std::string> models;     ///< registered model names; empty: every registered model
  models::ModelSettings settings;      ///< the models' own options
  double characteristic_length = 1.0;  ///< m, the length scale of the sample-point keys
  /// The large-load variant multiplies every load (and Dirichlet value) by this; 0: the factor
  /// that makes the linear reference's max |u| 20 % of characteristic_length.
  double large_load_factor = 0;
  double nu = 0.3, E = 1.0;                       ///< recorded
  std::function<void(nlohmann::json&)> describe;  ///< adds geometry/load inputs to the JSON
  /// Called after each small-load run (model, resolution name, problem, u, u_ref), e.g. for the
  /// cantilever's neutral-axis curve; then `finish` once with the output directory.
  std::function<void(const std::string&, const std::string&, const mesh::Problem&,
                     const Eigen::MatrixX3d&, const Eigen::MatrixX3d&)>
      per_run;
  std::function<void(const std::string& out_dir, nlohmann::json& record)> finish;
};

StructuralSpec shear_beam_spec(const CommonOptions& o);
StructuralSpec l_shape_spec(const CommonOptions& o);
StructuralSpec cantilever_spec(const CommonOptions& o);
/// Writes <name>.csv (one row per model and resolution: model, resolution, nodes, mean/sd/max
/// of err_rel and err_nrm, solve_s), <name>_large.csv, <name>.json and the per-node files, and
/// returns the small-load rows of <name>.csv. The large-load rows (geometrically nonlinear
/// models, up to 10,000 nodes, and the row `linear-reference`: the linear reference scaled by
/// the load factor) are measured against a finite-strain St. Venant-Kirchhoff reference
/// converged on the same coarse mesh (at most kFiniteStrainMaxDofs DOFs; its table and
/// whether it converged are in the JSON).
CsvTable run_structural(const StructuralSpec& spec, const CommonOptions& o);

/// ν ∈ {0, 0.2, 0.3, 0.4, 0.45, 0.49} (and 0.499 with `all`) on the cantilever (16x4x4,
/// 32x8x8) and the shear beam (8x8x24), every model against a reference converged at each ν
/// (to 1 % from ν = 0.49 on): poisson.csv (study, nu, then the structural columns) and
/// poisson.json.
void run_poisson(const CommonOptions& o);

/// Runs a user's study from a deal.II parameter file; print_parameters writes the annotated
/// defaults to stdout instead.
void run_parameter_file(const std::string& path, const CommonOptions& o);
/// The study a parameter file describes (its problem per resolution, models, rule), as
/// run_parameter_file runs it; the file's reference tolerance, DOF cap and large-load switch are
/// written into opts. Throws InputError naming the file and the parameter.
StructuralSpec read_parameter_file(const std::string& path, CommonOptions& opts);
void print_default_parameters();

/// The options as JSON (recorded in every result; `reproduce` compares them to skip up-to-date
/// studies).
nlohmann::json options_json(const CommonOptions& o);

}  // namespace mssfem::experiments
