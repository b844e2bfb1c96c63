// The Q1 (trilinear) consistent mass matrix M_ab = int rho N_a N_b dV (times the 3x3 identity).
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "mssfem/models/brick_fem.hpp"

namespace mssfem::models {

mss::SparseMatrix q1_consistent_mass(const mesh::HexMesh& mesh, double rho) {
  if (!(rho > 0) || !std::isfinite(rho))
    throw InputError("q1_consistent_mass: density rho = " + std::to_string(rho) +
                     " must be > 0");
  // 2x2x2 Gauss is exact: N_a N_b det J is at most cubic in each reference coordinate.
  const double g = 0.5 / std::sqrt(3.0);
  const std::array<double, 2> s = {0.5 - g, 0.5 + g};  // Gauss points on [0, 1], weight 1/2
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(static_cast<size_t>(mesh.num_bricks()) * 64 * 3);
  for (int b = 0; b < mesh.num_bricks(); ++b) {
    const Eigen::Matrix<double, 8, 3> X = mesh::brick_nodes(mesh, b);
    Eigen::Matrix<double, 8, 8> Me = Eigen::Matrix<double, 8, 8>::Zero();
    for (double s1 : s)
      for (double s2 : s)
        for (double s3 : s) {
          const std::array<double, 3> p = {s1, s2, s3};
          Eigen::Matrix<double, 8, 1> N;
          Eigen::Matrix<double, 8, 3> dN;  // dN_a / ds_k on the unit cube
          for (int a = 0; a < 8; ++a) {
            const std::array<int, 3> bit = {a & 1, (a >> 1) & 1, (a >> 2) & 1};
            std::array<double, 3> f{}, df{};
            for (int k = 0; k < 3; ++k) {
              f[k] = bit[k] ? p[k] : 1 - p[k];
              df[k] = bit[k] ? 1 : -1;
            }
            N(a) = f[0] * f[1] * f[2];
            dN(a, 0) = df[0] * f[1] * f[2];
            dN(a, 1) = f[0] * df[1] * f[2];
            dN(a, 2) = f[0] * f[1] * df[2];
          }
          const double detJ = (X.transpose() * dN).determinant();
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
