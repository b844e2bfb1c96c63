#pragma once
// Corrective laws (model.md section 4): how an element's face forces F_i (step 3) and their
// derivatives follow from its kinematics (steps 1-2). Each law is one small class in
// corrective_laws.cpp; kCorrectiveRules names the rules.
#include <Eigen/Core>
#include <string>

#include "mssfem/mesh/choices.hpp"

namespace mssfem::mss {

/// How F_i, the force through the brick face normal to i, is obtained (model.md section 4).
enum class CorrectiveRule {
  deformation,  ///< sigma_i = lambda (J - 1) + 2 mu eps_i (default; not conservative)
  trace,        ///< sigma_i = lambda sum eps + 2 mu eps_i (conservative, symmetric tangent)
  applied,      ///< F_i given per element, times the load scale (single-brick tensile test)
  none          ///< no corrective forces
};
inline constexpr Choice<CorrectiveRule> kCorrectiveRuleChoices[] = {
    {CorrectiveRule::deformation, "deformation",
     "sigma_i = lambda (J - 1) + 2 mu eps_i (not conservative)"},
    {CorrectiveRule::trace, "trace", "sigma_i = lambda tr(eps) + 2 mu eps_i (conservative)"},
    {CorrectiveRule::applied, "applied", "F_i the load carried through each brick's faces"},
    {CorrectiveRule::none, "none", "no corrective forces (springs only)"}};
/// Baudet's corrective-force rules (model.md section 4).
inline constexpr Choices<CorrectiveRule> kCorrectiveRules{"corrective rule",
                                                          kCorrectiveRuleChoices};
inline CorrectiveRule parse_corrective_rule(const std::string& name) {
  return kCorrectiveRules.parse(name);
}
inline std::string to_string(CorrectiveRule r) {
  return kCorrectiveRules.name(r);
}

struct CorrectiveSet;  // corrective.hpp

/// Kinematics of one element, model.md section 4 steps 1-2 (2D: the z entries keep these
/// initial values).
struct BrickKinematics {
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();     ///< column i = g_i (step 1)
  Eigen::Matrix3d d = Eigen::Matrix3d::Zero();     ///< column i = d_i = g_i / |g_i|
  Eigen::Matrix3d dJ = Eigen::Matrix3d::Zero();    ///< column i = dJ/dg_i
  Eigen::Vector3d len = Eigen::Vector3d::Ones();   ///< |g_i|
  Eigen::Vector3d eps = Eigen::Vector3d::Zero();   ///< eps_i = |g_i| / L_i - 1
  Eigen::Vector3d area = Eigen::Vector3d::Zero();  ///< rest face areas A_i (2D: unit thickness)
  double J = 1;                                    ///< det[g_x/Lx, g_y/Ly, g_z/Lz]
};

/// dF_i/dg_m at row i, columns 3m..3m+2.
using FaceForceJacobian = Eigen::Matrix<double, 3, 9>;

/// One rule for F_i (model.md section 4 step 3). Laws are stateless objects with static storage:
/// evaluating one costs a virtual call per element and allocates nothing.
class CorrectiveLaw {
 public:
  virtual ~CorrectiveLaw() = default;
  /// F_i of element e of `set` for i < set.dim and, when dF is given, dF_i/dg_m; F and *dF
  /// arrive zeroed. The set supplies the rest sizes L, the Lame parameters and the per-element
  /// given forces; load_scale is the solver's load factor (ForceModel::set_load_scale).
  virtual void face_forces(const CorrectiveSet& set, int e, const BrickKinematics& k,
                           double load_scale, Eigen::Vector3d& F, FaceForceJacobian* dF) const = 0;
  /// False when F_i = 0 always (`none`): elements add no force and models drop the set.
  virtual bool acts() const { return true; }
  /// True when the corrective tangent is symmetric by construction (`trace` is conservative,
  /// model.md section 4).
  virtual bool symmetric_tangent() const { return false; }
};

/// The law of a rule (a static object). Throws InputError for a value outside the enum.
const CorrectiveLaw& corrective_law(CorrectiveRule rule);

}  // namespace mssfem::mss
