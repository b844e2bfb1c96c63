#pragma once
// Internal to fem_reference (elasticity.cpp): the stress post-processor of the .vtu output and
// a deal.II Function wrapping a VectorField (body forces, exact solutions, vertex transforms).
#include <deal.II/base/function.h>
#include <deal.II/numerics/data_postprocessor.h>

#include "mssfem/fem_reference/fem_reference.hpp"

namespace mssfem::fem_reference::detail {

using namespace dealii;
constexpr int dim = 3;

// Post-processing: stress and von Mises from the displacement gradient.

class StressPostprocessor : public DataPostprocessor<dim> {
 public:
  StressPostprocessor(double lambda, double mu) : lambda_(lambda), mu_(mu) {}

  void evaluate_vector_field(const DataPostprocessorInputs::Vector<dim>& in,
                             std::vector<Vector<double>>& out) const override {
    for (size_t q = 0; q < in.solution_gradients.size(); ++q) {
      const auto& g = in.solution_gradients[q];  // g[component][direction]
      double eps[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          eps[i][j] = 0.5 * (g[static_cast<unsigned>(i)][j] + g[static_cast<unsigned>(j)][i]);
      const double tr = eps[0][0] + eps[1][1] + eps[2][2];
      double s[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s[i][j] = 2 * mu_ * eps[i][j] + (i == j ? lambda_ * tr : 0.0);
      auto& o = out[q];
      o[0] = s[0][0];
      o[1] = s[1][1];
      o[2] = s[2][2];
      o[3] = s[1][2];
      o[4] = s[0][2];
      o[5] = s[0][1];
      o[6] = std::sqrt(0.5 * ((s[0][0] - s[1][1]) * (s[0][0] - s[1][1]) +
                              (s[1][1] - s[2][2]) * (s[1][1] - s[2][2]) +
                              (s[2][2] - s[0][0]) * (s[2][2] - s[0][0])) +
                       3 * (s[1][2] * s[1][2] + s[0][2] * s[0][2] + s[0][1] * s[0][1]));
    }
  }
  std::vector<std::string> get_names() const override {
    return {"sigma_xx", "sigma_yy", "sigma_zz", "sigma_yz", "sigma_xz", "sigma_xy", "von_mises"};
  }
  std::vector<DataComponentInterpretation::DataComponentInterpretation>
  get_data_component_interpretation() const override {
    return std::vector<DataComponentInterpretation::DataComponentInterpretation>(
        7, DataComponentInterpretation::component_is_scalar);
  }
  UpdateFlags get_needed_update_flags() const override { return update_gradients; }

 private:
  double lambda_, mu_;
};

class FieldFunction : public Function<dim> {
 public:
  explicit FieldFunction(VectorField f) : Function<dim>(dim), f_(std::move(f)) {}
  void vector_value(const Point<dim>& x, Vector<double>& v) const override {
    const Eigen::Vector3d r = f_(Eigen::Vector3d(x[0], x[1], x[2]));
    for (unsigned c = 0; c < dim; ++c) v[c] = r[c];
  }
  double value(const Point<dim>& x, const unsigned c) const override {
    return f_(Eigen::Vector3d(x[0], x[1], x[2]))[c];
  }

 private:
  VectorField f_;
};

}  // namespace mssfem::fem_reference::detail
