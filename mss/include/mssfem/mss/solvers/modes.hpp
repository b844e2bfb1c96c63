#pragma once
// Zero-energy modes of the reduced rest stiffness (model.md section 5): one M2 brick has 16
// springs for 18 internal DOFs, hence 3 twist modes; they survive in columns one brick thick.
#include <Eigen/Core>
#include <vector>

#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::mss {

struct ZeroModeReport {
  int free_dofs = 0;          ///< DOFs after removing the fixed ones
  int nullity = 0;            ///< singular values <= rel_tol * sigma_max of the reduced tangent
  int rigid_modes = 0;        ///< rigid-body motions compatible with the fixed DOFs (0..6)
  int zero_energy_modes = 0;  ///< nullity - rigid_modes: the mechanisms (twist modes)
  double sigma_max = 0;
  Eigen::MatrixXd right_null;  ///< free_dofs by nullity: K_ff v = 0
  Eigen::MatrixXd left_null;   ///< free_dofs by nullity: K_ff^T w = 0 (solvability of loads)
};

/// Rigid-body motions (3N by 6: translations x, y, z; rotations about x, y, z through the
/// centroid) of the rest configuration `x` (flat 3N).
Eigen::MatrixXd rigid_modes(const Eigen::VectorXd& x);

/// Counts the zero-energy modes of the tangent at `x` (rest by default) with `fixed_dofs`
/// removed (sorted or not; planar models add their z DOFs). Dense SVD: throws InputError if the
/// reduced system has more than max_dense_dofs DOFs.
ZeroModeReport count_zero_energy_modes(const ForceModel& model, std::vector<int> fixed_dofs,
                                       const Eigen::VectorXd* x = nullptr, double rel_tol = 1e-9,
                                       int max_dense_dofs = 4000);

/// The fixed DOFs of a planar model (every z DOF) merged with `fixed_dofs`, sorted, unique.
std::vector<int> with_planar_dofs(const ForceModel& model, std::vector<int> fixed_dofs);

}  // namespace mssfem::mss
