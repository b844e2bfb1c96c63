// The Q1 (trilinear) consistent mass matrix M_ab = int rho N_a N_b dV (times the 3x3 identity).
#include <Eigen/LU>
#include <cmath>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/mesh/trilinear.hpp"
#include "mssfem/models/brick_fem.hpp"

namespace mssfem::models {

mss::SparseMatrix q1_consistent_mass(const mesh::HexMesh& mesh, double rho) {
  mesh::validate_density(rho, "q1_consistent_mass");
  if (!(rho > 0))  // a mass matrix needs mass
    throw InputError("q1_consistent_mass: density rho = " + std::to_string(rho) +
                     " must be > 0");
  // The 2x2x2 rule on [0,1]^3 is exact: N_a N_b det J is at most cubic in each coordinate.
  namespace tl = mesh::trilinear;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(mesh.num_bricks()) * 64 * 3);
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const tl::Corners X = mesh::brick_nodes(mesh, b);
    Eigen::Matrix<double, 8, 8> Me = Eigen::Matrix<double, 8, 8>::Zero();
    for (double s1 : tl::kGaussS)
      for (double s2 : tl::kGaussS)
        for (double s3 : tl::kGaussS) {
          const Eigen::Vector3d s(s1, s2, s3);
          const tl::Values N = tl::values(s);
          const double detJ = tl::jacobian(X, s).determinant();
          if (!(detJ > 0))
            throw InputError("q1_consistent_mass: brick " + std::to_string(b) +
                             " is inverted or degenerate (det J = " + std::to_string(detJ) +
                             " at a Gauss point)");
          Me.noalias() += (rho * detJ / 8.0) * N * N.transpose();
        }
    for (int a = 0; a < 8; ++a)
      for (int c = 0; c < 8; ++c)
        for (int r = 0; r < 3; ++r)
          trip.emplace_back(3 * mesh.bricks(b, a) + r, 3 * mesh.bricks(b, c) + r, Me(a, c));
  }
  mss::SparseMatrix M(3 * mesh.num_nodes(), 3 * mesh.num_nodes());
  M.setFromTriplets(trip.begin(), trip.end());
  return M;
}

}  // namespace mssfem::models
