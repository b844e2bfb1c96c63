#pragma once
// Internal to fem_reference: what the static solve (elasticity.cpp) and the modal analysis
// (modal.cpp) share: MPI start-up, the translation of errors and the isotropic element
// stiffness of step-8.
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/vector.h>

#include <algorithm>
#include <exception>
#include <string>
#include <vector>

#include "mssfem/mesh/error.hpp"
#include "postprocessing.hpp"
#include "problem_setup.hpp"

namespace mssfem::fem_reference::detail {

/// Initialises MPI (and deal.II's vector pools before it) if the caller has not.
void ensure_mpi();

/// Runs f(); InputError and SolverError pass through, any other exception (deal.II, Trilinos,
/// ARPACK) becomes a SolverError "fem_reference: <failure>: <what>".
template <class F>
auto translating_errors(const std::string& failure, F&& f) {
  try {
    return f();
  } catch (const InputError&) {
    throw;
  } catch (const SolverError&) {
    throw;
  } catch (const std::exception& e) {
    throw SolverError(where() + failure + ": " + e.what());
  }
}

/// The isotropic element stiffness K_ij = int (lambda div N_i div N_j + 2 mu eps(N_i):eps(N_j))
/// of an FESystem of dim equal scalar elements, through the scalar-gradient products
/// G_ab^{kl} = sum_q dN_a/dx_k dN_b/dx_l JxW (a <= b): K_ij = lambda G^{ci cj} + mu G^{cj ci}
/// + delta_{ci cj} mu tr G, 9x fewer flops than looping over all vector-valued shape pairs.
class IsotropicStiffness {
 public:
  explicit IsotropicStiffness(const FiniteElement<dim>& fe)
      : ndpc_(fe.n_dofs_per_cell()),
        nb_(fe.base_element(0).n_dofs_per_cell()),
        comp_(ndpc_),
        base_(ndpc_),
        rep_(nb_, 0),
        bgrad_(nb_),
        G_(static_cast<size_t>(nb_) * nb_ * 9) {
    for (unsigned i = 0; i < ndpc_; ++i) {
      comp_[i] = fe.system_to_component_index(i).first;
      base_[i] = fe.system_to_component_index(i).second;
      if (comp_[i] == 0) rep_[base_[i]] = i;  // a system DOF carrying base function base[i]
    }
  }
  unsigned component(unsigned i) const { return comp_[i]; }
  unsigned base(unsigned i) const { return base_[i]; }

  /// K (ndpc x ndpc, overwritten) on the cell fev was reinit'ed on (gradients and JxW).
  void cell_matrix(const FEValues<dim>& fev, double lambda, double mu, FullMatrix<double>& K) {
    std::fill(G_.begin(), G_.end(), 0.0);
    for (unsigned q = 0; q < fev.n_quadrature_points; ++q) {
      const double jxw = fev.JxW(q);
      for (unsigned b = 0; b < nb_; ++b) bgrad_[b] = fev.shape_grad(rep_[b], q);
      for (unsigned a = 0; a < nb_; ++a) {
        const Tensor<1, dim> ga = bgrad_[a] * jxw;
        for (unsigned b = a; b < nb_; ++b) {
          double* g = &G_[(a * nb_ + b) * 9];
          const Tensor<1, dim>& gb = bgrad_[b];
          for (unsigned k = 0; k < dim; ++k)
            for (unsigned l = 0; l < dim; ++l) g[3 * k + l] += ga[k] * gb[l];
        }
      }
    }
    for (unsigned i = 0; i < ndpc_; ++i) {
      const unsigned ci = comp_[i], a = base_[i];
      for (unsigned j = i; j < ndpc_; ++j) {
        const unsigned cj = comp_[j], b = base_[j];
        // G_ab^{kl} for a > b is G_ba^{lk}
        auto g = [&](unsigned k, unsigned l) {
          return a <= b ? G_[(a * nb_ + b) * 9 + 3 * k + l] : G_[(b * nb_ + a) * 9 + 3 * l + k];
        };
        double v = lambda * g(ci, cj) + mu * g(cj, ci);
        if (ci == cj) v += mu * (g(0, 0) + g(1, 1) + g(2, 2));
        K(i, j) = v;
        K(j, i) = v;
      }
    }
  }

  /// The scalar mass products int rho N_a N_b of the cell: M_ij = delta_{ci cj} (...)(a, b).
  void cell_mass(const FEValues<dim>& fev, double rho, FullMatrix<double>& M) const {
    M = 0;
    for (unsigned q = 0; q < fev.n_quadrature_points; ++q) {
      const double w = rho * fev.JxW(q);
      for (unsigned i = 0; i < ndpc_; ++i) {
        const double ni = fev.shape_value(i, q) * w;
        for (unsigned j = i; j < ndpc_; ++j)
          if (comp_[i] == comp_[j]) M(i, j) += ni * fev.shape_value(j, q);
      }
    }
    for (unsigned i = 0; i < ndpc_; ++i)
      for (unsigned j = 0; j < i; ++j) M(i, j) = M(j, i);
  }

 private:
  unsigned ndpc_, nb_;
  std::vector<unsigned> comp_, base_, rep_;
  std::vector<Tensor<1, dim>> bgrad_;
  std::vector<double> G_;
};

}  // namespace mssfem::fem_reference::detail
