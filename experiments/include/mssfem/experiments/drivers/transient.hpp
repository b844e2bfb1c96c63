#pragma once
// The transient study: the cantilever of the modal study (modal.hpp) released from rest under
// suddenly applied gravity (-y, 9.81 m/s^2, rho = 1 kg/m^3, a dead load), for 3 periods of its
// first mode; every model in its linear response with lumped mass and three integrators
// (velocity Verlet at 0.9 of the stable step; Newmark average acceleration and implicit Euler
// at T1 / 200), the finite elements also with consistent mass (deal.II, Newmark); against a
// consistent-mass FEM reference, exact in time by mode acceleration and converged in h, p and
// the modes kept, evaluated at each model's own times. Model error and integrator error are
// told apart by the integrators: Newmark and Verlet add no numerical damping, implicit Euler does.
#include <Eigen/Core>

#include "mssfem/experiments/drivers/studies.hpp"

namespace mssfem::experiments {

/// The period of a history u(t): twice the mean spacing of its crossings of its own mean, in
/// either direction (linear interpolation between samples), s; NaN with fewer than 2 crossings.
double history_period(const Eigen::VectorXd& t, const Eigen::VectorXd& u);

/// `mssfem transient`: transient.csv, transient.md, transient.json and, with node files,
/// transient_<model>[-<mass>]_<res>_<integrator>.csv (t, ux, uy, uz, ux_ref, uy_ref, uz_ref of
/// the tip corner (0.4, 0, 0)).
void run_transient(const CommonOptions& o);

}  // namespace mssfem::experiments
