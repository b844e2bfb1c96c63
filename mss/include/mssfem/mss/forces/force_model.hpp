#pragma once
// One interface for both spring models (Baudet springs + corrective forces, Van Gelder springs).
//
// Sign convention (everything on flat 3N vectors, node-major x0 y0 z0 x1 ...):
//  - energy(x)  = W(x), the elastic spring energy sum_s 1/2 k_s (l_s - L0_s)^2. The corrective
//                 forces of the `deformation` (and `applied`) rule are NOT derived from an energy,
//                 so W does not include them; energy(x) is the spring part only for every rule.
//  - forces(x)  = internal nodal forces f = -dW/dx + f_corr(x): spring forces plus the
//                 non-conservative corrective part. Equilibrium: forces(x) + f_ext = 0.
//  - tangent(x) = K = -df/dx (corrective part included; unsymmetric for `deformation`).
//  - energy_gradient(x) = dW/dx and energy_hessian(x) = d2W/dx2: the spring part only (IPC-style
//                 names for optimisers), so energy_gradient = -forces when there is no corrective.
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {

using SparseMatrix = Eigen::SparseMatrix<double>;

/// Flat 3N vector from #N by 3 and back.
Eigen::VectorXd flatten(const Eigen::MatrixX3d& m);
Eigen::MatrixX3d unflatten(const Eigen::VectorXd& v);

class ForceModel {
 public:
  virtual ~ForceModel() = default;
  virtual int num_nodes() const = 0;
  int num_dofs() const { return 3 * num_nodes(); }
  /// Rest positions, flat 3N.
  virtual const Eigen::VectorXd& rest_positions() const = 0;
  /// Lumped nodal masses (#N), kg: rho V / 8 per brick corner summed (rho A / 4 in 2D).
  virtual const Eigen::VectorXd& masses() const = 0;

  virtual double energy(const Eigen::VectorXd& x) const = 0;
  virtual Eigen::VectorXd forces(const Eigen::VectorXd& x) const = 0;
  virtual SparseMatrix tangent(const Eigen::VectorXd& x) const = 0;
  /// tangent(x) into K, reusing K's storage when K already has the tangent's size and nonzero
  /// count (a Newton loop assembling many tangents then allocates, and page-faults, only once).
  virtual void tangent_into(const Eigen::VectorXd& x, SparseMatrix& K) const { K = tangent(x); }
  virtual Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const = 0;
  virtual SparseMatrix energy_hessian(const Eigen::VectorXd& x) const = 0;
  /// True when tangent() is symmetric by construction (no corrective or the `trace` rule).
  virtual bool symmetric_tangent() const = 0;
  /// Scales load-dependent internal forces (the `applied` corrective rule) during load stepping.
  virtual void set_load_scale(double /*s*/) {}
  /// Planar models (2D) have every z DOF fixed; the solvers add them to the Dirichlet set.
  virtual bool planar() const { return false; }
};

struct LatticeSprings;   // mss/src/lattice/lattice_springs.hpp
struct ScatterSchedule;  // mss/src/forces/tangent_pattern.hpp

/// Springs plus optional corrective elements: the concrete model behind every factory.
class MassSpringModel final : public ForceModel {
 public:
  MassSpringModel(Eigen::MatrixX3d rest_nodes, SpringSet springs, Eigen::VectorXd masses,
                  std::optional<CorrectiveSet> corrective = std::nullopt, bool planar = false);
  ~MassSpringModel() override;

  int num_nodes() const override { return static_cast<int>(masses_.size()); }
  const Eigen::VectorXd& rest_positions() const override { return rest_; }
  const Eigen::VectorXd& masses() const override { return masses_; }
  double energy(const Eigen::VectorXd& x) const override;
  Eigen::VectorXd forces(const Eigen::VectorXd& x) const override;
  SparseMatrix tangent(const Eigen::VectorXd& x) const override;
  void tangent_into(const Eigen::VectorXd& x, SparseMatrix& K) const override;
  Eigen::VectorXd energy_gradient(const Eigen::VectorXd& x) const override;
  SparseMatrix energy_hessian(const Eigen::VectorXd& x) const override;
  bool symmetric_tangent() const override;
  void set_load_scale(double s) override { load_scale_ = s; }
  bool planar() const override { return planar_; }

  const SpringSet& springs() const { return springs_; }
  const std::optional<CorrectiveSet>& corrective() const { return corrective_; }
  /// Kept for tests/mss/test_finite_strain.cpp, which changes a brick's `applied` F_i between
  /// solves; builders pass them in ModelOptions::applied_face_forces instead.
  CorrectiveSet* corrective_mutable() { return corrective_ ? &*corrective_ : nullptr; }
  /// Spring forces only (= -energy_gradient) and corrective forces only, flat 3N.
  Eigen::VectorXd spring_forces(const Eigen::VectorXd& x) const;
  Eigen::VectorXd corrective_forces(const Eigen::VectorXd& x) const;

  /// One symplectic Euler step, in place: v += dt minv (forces(x) + f_ext), then x += dt v.
  /// minv is per DOF (0 at fixed DOFs, which then keep x and v). Without corrective forces the
  /// spring force pass and the update are fused in one sweep over the nodes (each node's x, v
  /// read and written once); with them, forces(x) is evaluated first. On a full box lattice the
  /// sweep uses a direction-major layout (lattice_springs.hpp), otherwise the CSR one; each sums
  /// a node's forces in its own fixed order, so the step can differ from forces(x) in the last
  /// bits. Bitwise deterministic and independent of the thread count.
  void symplectic_euler_step(Eigen::VectorXd& x, Eigen::VectorXd& v, double dt,
                             const Eigen::VectorXd& minv, const Eigen::VectorXd& f_ext) const;
  /// Bytes the fused springs-only step reads and writes per call (arrays touched once each).
  double fused_step_bytes() const;

 private:
  friend class ExplicitStepper;
  struct Pattern;
  const Pattern& pattern(bool with_corrective) const;  ///< built once, on first use
  /// Direction-major springs of a full box lattice (lattice_springs.hpp), or null; built on the
  /// first fused step.
  const LatticeSprings* lattice() const;
  void assemble(const Eigen::VectorXd& x, bool with_corrective, SparseMatrix& K) const;
  void check(const Eigen::VectorXd& x) const;

  Eigen::VectorXd rest_, masses_;
  SpringSet springs_;
  std::optional<CorrectiveSet> corrective_;
  bool planar_ = false;
  double load_scale_ = 1.0;
  template <class Sink>
  void spring_sweep(const double* x, double* xw, Sink&& sink) const;
  // Springs by lower node (CSR over the lower node, original order kept): upper node, k, L0.
  // The sweep visits nodes in ascending order and accumulates the upper nodes' shares in a
  // per-thread ring of up_span_ + 1 nodes: each node's sum has one order for every thread count.
  std::vector<int> up_ptr_, up_q_;
  std::vector<double> up_k_, up_L0_;
  int up_span_ = 0;
  /// f += corrective forces at x (flat 3N), scattered by corrective_schedule_.
  void add_corrective_forces(const Eigen::VectorXd& x, Eigen::VectorXd& f) const;
  // Corrective elements in groups that scatter to disjoint nodes (tangent_pattern.hpp): each
  // node sums its elements' shares in one order for every thread count.
  std::unique_ptr<ScatterSchedule> corrective_schedule_;
  mutable std::mutex pattern_mutex_;
  mutable std::unique_ptr<Pattern> pattern_[2];  // [0] springs only, [1] with corrective
  mutable std::once_flag lattice_once_;
  mutable std::unique_ptr<LatticeSprings> lattice_;
};

enum class ModelKind { baudet, vangelder };

struct ModelOptions {
  ModelKind kind = ModelKind::baudet;
  CorrectiveRule rule = CorrectiveRule::deformation;  ///< Baudet only
  int tets_per_brick = 6;                             ///< Van Gelder 3D only: 5 or 6
  NegativeStiffness negative_stiffness = NegativeStiffness::reject;
  /// Baudet rule `applied` only: F_i per brick (#bricks by 3, N, before the solver's load scale;
  /// model.md section 4). Empty: the problem's (the factories from a mesh::Problem: see
  /// with_problem_loads), or zero (the factories from a mesh and a material).
  Eigen::MatrixX3d applied_face_forces = Eigen::MatrixX3d();
};

/// The Baudet model's corrective elements of opt (none for rule `none` or Van Gelder):
/// baudet_corrective, with rule `applied`'s F_i set from opt.applied_face_forces when given
/// (InputError unless one row per brick).
std::optional<CorrectiveSet> corrective_elements(const mesh::HexMesh& mesh,
                                                 const mesh::Material& material,
                                                 const ModelOptions& opt);

/// Lumped masses rho V0 / 8 per brick corner, summed (model.md section 4).
Eigen::VectorXd lumped_masses(const mesh::HexMesh& mesh, double rho);

/// 3D model on a brick mesh. Throws InputError for bad material (E, nu, rho) or bricks, or for
/// applied_face_forces (rule `applied`) without one row per brick.
std::unique_ptr<MassSpringModel> make_model(const mesh::HexMesh& mesh,
                                            const mesh::Material& material,
                                            const ModelOptions& opt = {});
/// opt, and for the Baudet rule `applied` without applied_face_forces the problem's: F_i =
/// applied_face_forces(bricks, consistent_nodal_loads(problem)), the external load on each
/// brick's +i face corners (model.md section 4, variant `applied`). `bricks` is the problem's
/// mesh or a subset of its bricks over all of its nodes. The material and the bricks are checked
/// first (InputError as make_model).
ModelOptions with_problem_loads(const mesh::Problem& problem, const mesh::HexMesh& bricks,
                                ModelOptions opt);
/// The model of a problem: make_model(problem.mesh, problem.material, with_problem_loads(...)).
/// Every builder from a mesh::Problem (the registry, solve_static(Problem)) uses it.
std::unique_ptr<MassSpringModel> make_model(const mesh::Problem& problem,
                                            const ModelOptions& opt = {});
/// 2D Baudet model on rectangles (z = 0, planar).
std::unique_ptr<MassSpringModel> make_baudet_model_2d(const RectMesh& mesh,
                                                      const mesh::Material& material,
                                                      CorrectiveRule rule);
/// 2D Van Gelder model on triangles (z = 0, planar); masses rho |T| / 3 per vertex.
std::unique_ptr<MassSpringModel> make_vangelder_model_2d(const Eigen::MatrixX2d& nodes,
                                                         const Eigen::MatrixX3i& triangles,
                                                         const mesh::Material& material);

}  // namespace mssfem::mss
