#pragma once
// The mass-spring models brick by brick (model.md sections 1 and 4): every spring and corrective
// force of the Baudet and Van Gelder models lives inside one brick's 8 corners, so a model is a
// sum over bricks of pure functions of the corner positions. MassSpringModel merges the bricks'
// springs (a shared spring's stiffness is the sum of its bricks', model.md section 4) from the
// same per-brick tables (baudet_brick_springs, vangelder_brick_springs) and evaluates the same
// corrective kernel (element_corrective_forces); a distributed solver assembles these kernels
// over the bricks it owns, like Q1 elements.
//
// Sign convention (ForceModel's): brick_forces = -dW_b/dx + f_corr,b, the internal forces of
// brick b on its corners; brick_tangent = -d brick_forces / dx. Summed over the bricks they are
// MassSpringModel::forces and tangent (to round-off: a merged spring sums its stiffness first).
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/corrective.hpp"
#include "mssfem/mss/forces/force_model.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {

using BrickTangent = Eigen::Matrix<double, 24, 24>;  ///< row 3a + r, column 3b + s

/// A spring model in per-brick form.
struct BrickModel {
  mesh::BrickCorners corners;  ///< #B by 8 global node indices (the mesh's bricks)
  /// #B + 1 offsets: brick b's springs are springs[offset[b] .. offset[b + 1]).
  std::vector<int> offset;
  std::vector<BrickSpring> springs;  ///< local corners, N/m, m
  /// Corrective elements, element e = brick e (Baudet with a rule other than `none`).
  std::optional<CorrectiveSet> corrective;
  double load_scale = 1.0;  ///< the `applied` rule's load factor (ForceModel::set_load_scale)
  int num_bricks() const { return static_cast<int>(corners.rows()); }
};

/// The per-brick form of make_model(mesh, material, opt): same validation, same springs and
/// corrective elements. The mesh may hold a subset of a mesh's bricks over all of its nodes
/// (nodes of no brick allowed). Throws InputError as make_model does.
BrickModel make_brick_model(const mesh::HexMesh& mesh, const mesh::Material& material,
                            const ModelOptions& opt = {});
/// The per-brick form of make_model(problem, opt) on `bricks`, a subset of the problem's bricks
/// over all of its nodes: make_brick_model(bricks, problem.material, with_problem_loads(problem,
/// bricks, opt)), so that rule `applied` carries the problem's F_i.
BrickModel make_brick_model(const mesh::Problem& problem, const mesh::HexMesh& bricks,
                            const ModelOptions& opt = {});

/// Corner positions of brick b from a flat 3N vector (column a = corner a), metres.
ElementPositions brick_positions(const BrickModel& m, int b, const Eigen::VectorXd& x);

/// 1/2 sum k (l - L0)^2 over brick b's springs (model.md section 1), J.
double brick_energy(const BrickModel& m, int b, const ElementPositions& xe);
/// Internal forces of brick b on its 8 corners (3 by 8, N): springs plus corrective forces.
Eigen::Matrix<double, 3, 8> brick_forces(const BrickModel& m, int b, const ElementPositions& xe);
/// K_b = -d brick_forces / dx (24 by 24; unsymmetric for the `deformation` rule).
BrickTangent brick_tangent(const BrickModel& m, int b, const ElementPositions& xe);

/// d2/dx2 of 1/2 k (l - L0)^2 for a spring of vector d = x_q - x_p: the block K_qq = K_pp =
/// -K_pq = k [e e^T + (1 - L0/l)(I - e e^T)], e = d / l (model.md section 1); zero when l = 0.
Eigen::Matrix3d spring_hessian_block(const Eigen::Vector3d& d, double k, double rest_length);

}  // namespace mssfem::mss
