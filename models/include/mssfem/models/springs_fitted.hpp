#pragma once
// `springs-fitted`: the best a pure spring brick can do. The 28 springs joining every pair of a
// brick's corners get stiffnesses k >= 0 fitted by non-negative least squares to the fem-q1i
// element stiffness (the identification approach of Lloyd et al. 2007 and Natsupakpong &
// Cavusoglu 2010): min_k || sum_s k_s K_s - K_q1i ||_F, K_s the rest stiffness of a unit spring.
#include <Eigen/Core>
#include <array>
#include <memory>

#include "mssfem/mesh/problem.hpp"
#include "mssfem/mss/forces/force_model.hpp"

namespace mssfem::models {

/// The 28 corner pairs (a, b), a < b, corners a = sx + 2 sy + 4 sz: 12 edges, 12 face
/// diagonals, 4 body diagonals, in that order.
const std::array<std::array<int, 2>, 28>& brick_corner_pairs();

/// Rest stiffness (24 x 24, DOF 3 a + r) of springs of stiffness k[s] (N/m) on the pairs of
/// brick_corner_pairs() of a brick with rest corners X: k n n^T on the two diagonal blocks of
/// each pair, -k n n^T off them.
Eigen::Matrix<double, 24, 24> pair_spring_stiffness(const Eigen::Matrix<double, 8, 3>& X,
                                                    const std::array<double, 28>& k);

/// min ||A x - b||_2 subject to x >= 0 (Lawson & Hanson 1974, Solving Least Squares Problems,
/// ch. 23, algorithm NNLS). Throws SolverError if it does not finish in 3 n outer iterations.
Eigen::VectorXd nnls(const Eigen::MatrixXd& A, const Eigen::VectorXd& b);

struct SpringFit {
  std::array<double, 28> k{};  ///< stiffness of each pair of brick_corner_pairs(), N/m, >= 0
  double residual = 0;         ///< ||K_fit - K_target||_F / ||K_target||_F
  /// The same on the homogeneous-strain block Q_s^T K Q_s (the patch-test stiffness).
  double strain_residual = 0;
};

/// Fits the 28 pair springs of a brick with rest corners X (8 by 3, metres) to K_target in the
/// basis Q = [rigid | homogeneous strain | higher modes] (orthonormal), minimising the Frobenius
/// norm of Q^T (K_fit - K_target) Q with its strain-strain block weighted by strain_weight
/// (1: the plain Frobenius fit of K; large: the patch-test stiffness first).
SpringFit fit_brick_springs(const Eigen::Matrix<double, 8, 3>& X,
                            const Eigen::Matrix<double, 24, 24>& K_target,
                            double strain_weight = 1.0);

/// Weight of the homogeneous-strain block in the springs-fitted model. With weight 1 the fit is
/// not consistent: on the gravity cantilever its error grows with resolution (mean_nrm 11.9 /
/// 8.6 / 16.8 % at 4x1x1 / 8x2x2 / 16x4x4), because a brick whose homogeneous stiffness is wrong
/// converges to another material; with 1e3 it falls (31.8 / 15.1 / 7.7 %).
constexpr double kFittedStrainWeight = 1e3;

/// The largest residuals over a mesh's brick shapes, and how many shapes were fitted.
struct FitReport {
  double residual = 0, strain_residual = 0;
  int shapes = 0;
};

/// The springs-fitted model: springs only, fitted per brick shape to fem-q1i of the material
/// (the bricks of a lattice share one fit); `report`, if given, receives the fit's residuals.
std::unique_ptr<mss::ForceModel> make_springs_fitted_model(
    const mesh::HexMesh& mesh, const mesh::Material& material, FitReport* report = nullptr,
    double strain_weight = kFittedStrainWeight);

}  // namespace mssfem::models
