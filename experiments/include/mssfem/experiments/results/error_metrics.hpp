#pragma once
// Per-node displacement error against the reference (model.md section 7).
#include <Eigen/Core>
#include <vector>

namespace mssfem::experiments {

struct ErrorStats {
  double mean = 0, sd = 0, max = 0;
};

struct NodeErrors {
  Eigen::VectorXd err_rel;  ///< #N: e_n / |u_ref(x_n)| (0 on Dirichlet nodes)
  Eigen::VectorXd err_nrm;  ///< #N: e_n / max_m |u_ref(x_m)| (0 on Dirichlet nodes)
  ErrorStats rel, nrm;      ///< over the nodes not on a Dirichlet boundary
  int counted = 0;
};

/// e_n = |u(n) - u_ref(n)| for every node with excluded[n] == false; the relative measure skips
/// nodes with |u_ref| <= 1e-12 max |u_ref| (where the paper's measure is undefined). SD is the
/// population standard deviation.
NodeErrors node_errors(const Eigen::MatrixX3d& u, const Eigen::MatrixX3d& u_ref,
                       const std::vector<bool>& excluded);

}  // namespace mssfem::experiments
