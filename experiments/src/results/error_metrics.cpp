#include "mssfem/experiments/results/error_metrics.hpp"

#include <cmath>
#include <stdexcept>

namespace mssfem::experiments {
namespace {
ErrorStats stats(const std::vector<double>& v) {
  ErrorStats s;
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) {
    sum += x;
    s.max = std::max(s.max, x);
  }
  s.mean = sum / static_cast<double>(v.size());
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.sd = std::sqrt(var / static_cast<double>(v.size()));
  return s;
}
}  // namespace

NodeErrors node_errors(const Eigen::MatrixX3d& u, const Eigen::MatrixX3d& u_ref,
                       const std::vector<bool>& excluded) {
  if (u.rows() != u_ref.rows() || static_cast<size_t>(u.rows()) != excluded.size())
    throw std::invalid_argument("node_errors: size mismatch");
  const Eigen::Index n = u.rows();
  double ref_max = 0;
  for (Eigen::Index i = 0; i < n; ++i) ref_max = std::max(ref_max, u_ref.row(i).norm());
  NodeErrors out;
  out.err_rel = Eigen::VectorXd::Zero(n);
  out.err_nrm = Eigen::VectorXd::Zero(n);
  std::vector<double> rel, nrm;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (excluded[static_cast<size_t>(i)]) continue;
    const double e = (u.row(i) - u_ref.row(i)).norm();
    const double r = u_ref.row(i).norm();
    out.err_nrm[i] = ref_max > 0 ? e / ref_max : 0.0;
    nrm.push_back(out.err_nrm[i]);
    if (r > 1e-12 * ref_max) {
      out.err_rel[i] = e / r;
      rel.push_back(out.err_rel[i]);
    }
  }
  out.counted = static_cast<int>(nrm.size());
  out.rel = stats(rel);
  out.nrm = stats(nrm);
  return out;
}

}  // namespace mssfem::experiments
