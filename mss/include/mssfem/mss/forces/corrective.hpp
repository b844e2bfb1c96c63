#pragma once
// Per-brick corrective forces of model.md section 4 (paper eq. 4, 10, 11 with the coefficient
// doubled, model.md section 6.1) and their 2D analogue for rectangles (eq. 3, 4).
#include <Eigen/Core>

#include "mssfem/mesh/hex_mesh.hpp"
#include "mssfem/mss/forces/corrective_laws.hpp"
#include "mssfem/mss/forces/springs.hpp"

namespace mssfem::mss {

/// c_ij for a brick (row i = loaded axis, column j = corrected axis, c_ii = 0), model.md
/// section 4: c_ij = -(D (nu (k^2 + i^2) - i^2) + 6 nu i^2 k^2) / (24 i j k^2); cube:
/// (1 - 4 nu)/8 (eq. 11, doubled).
Eigen::Matrix3d corrective_coefficients(const Eigen::Vector3d& L, double nu);
/// 2D: c_ij = i (1 - 3 nu) / (4 j) (model.md section 3); the z row and column are zero.
Eigen::Matrix3d corrective_coefficients_2d(double lx, double ly, double nu);

/// Corrective elements: bricks (dim 3, 8 corners) or rectangles (dim 2, 4 corners, z = 0, unit
/// thickness). Positions are flat 3N vectors (node-major x, y, z).
struct CorrectiveSet {
  int dim = 3;
  CorrectiveRule rule = CorrectiveRule::deformation;  ///< its law: corrective_law(rule)
  Eigen::Matrix<int, Eigen::Dynamic, 8, Eigen::RowMajor> corners;  ///< 2D: first 4 used
  Eigen::MatrixX3d sizes;                                          ///< rest L (2D: Lz = 1)
  std::vector<Eigen::Matrix3d> c;                                  ///< c_ij per element
  double lambda = 0, mu = 0;  ///< Lame parameters (2D: plane-stress lambda)
  Eigen::MatrixX3d applied;   ///< #elements by 3: F_i for rule `applied`, N (scaled by load)
  int num_elements() const { return static_cast<int>(corners.rows()); }
  int num_corners() const { return dim == 3 ? 8 : 4; }
};

CorrectiveSet baudet_corrective(const mesh::HexMesh& mesh, double E, double nu,
                                CorrectiveRule rule);
CorrectiveSet baudet_corrective_2d(const RectMesh& mesh, double E, double nu, CorrectiveRule rule);

/// Sets the `applied` rule's F_i (#elements by 3, N); InputError unless one row per element.
void set_applied_face_forces(CorrectiveSet& set, const Eigen::MatrixX3d& F);
/// F_i of rule `applied` from #N by 3 nodal loads (model.md section 4, variant `applied`): the
/// load on each brick's +i face corners, along i (#bricks by 3, N; exact for the single-brick
/// tensile test, the paper's convention). Throws InputError unless loads has one row per node.
Eigen::MatrixX3d applied_face_forces(const mesh::HexMesh& mesh, const Eigen::MatrixX3d& loads);

/// Forces of element e on its corners (3 by num_corners), model.md section 4 steps 1-4:
/// g_i = mean edge vector along i, eps_i = |g_i|/L_i - 1, d_i = g_i/|g_i|, J = det[g_i/L_i],
/// F_i by the law of set.rule (corrective_laws.hpp), f_j = sum_{i != j} c_ij F_i, corner a gets
/// sum_j (2 s_j(a) - 1) f_j d_j. `load_scale` multiplies the `applied` F_i. Also returns the F_i
/// if F_out is given.
Eigen::Matrix<double, 3, 8> element_corrective_forces(const CorrectiveSet& set, int e,
                                                      const Eigen::VectorXd& x,
                                                      double load_scale = 1.0,
                                                      Eigen::Vector3d* F_out = nullptr);

/// d(force on corner a, component r) / d(x of corner b, component s) at row 3a+r, column 3b+s
/// (24 by 24; 2D uses the leading 12 by 12). Analytic derivative of element_corrective_forces.
Eigen::Matrix<double, 24, 24> element_corrective_jacobian(const CorrectiveSet& set, int e,
                                                          const Eigen::VectorXd& x,
                                                          double load_scale = 1.0);

/// Positions of one element's corners, column a = corner a (2D: the first 4 columns, z = 0),
/// metres.
using ElementPositions = Eigen::Matrix<double, 3, 8>;
/// The same two kernels as pure functions of element e's corner positions: the forms above
/// gather x at set.corners(e, .) and call these (the per-brick kernels of brick_kernels.hpp).
Eigen::Matrix<double, 3, 8> element_corrective_forces(const CorrectiveSet& set, int e,
                                                      const ElementPositions& xe,
                                                      double load_scale = 1.0,
                                                      Eigen::Vector3d* F_out = nullptr);
Eigen::Matrix<double, 24, 24> element_corrective_jacobian(const CorrectiveSet& set, int e,
                                                          const ElementPositions& xe,
                                                          double load_scale = 1.0);

}  // namespace mssfem::mss
