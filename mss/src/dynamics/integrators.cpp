// The table of time integrators (time_integrator.hpp): one line per integrator.
#include <string>

#include "dynamics/time_integrator.hpp"
#include "mssfem/mesh/error.hpp"

namespace mssfem::mss::detail {

// Each defined in its own file.
std::unique_ptr<TimeIntegrator> make_symplectic_euler(MovingBody& body, const DynamicsOptions& opt);
std::unique_ptr<TimeIntegrator> make_velocity_verlet(MovingBody& body, const DynamicsOptions& opt);
std::unique_ptr<TimeIntegrator> make_implicit_euler(MovingBody& body, const DynamicsOptions& opt);
std::unique_ptr<TimeIntegrator> make_newmark(MovingBody& body, const DynamicsOptions& opt);

namespace {

const IntegratorKind kIntegratorTable[] = {
    {Integrator::symplectic_euler, true, make_symplectic_euler},
    {Integrator::velocity_verlet, true, make_velocity_verlet},
    {Integrator::implicit_euler, false, make_implicit_euler},
    {Integrator::newmark, false, make_newmark}};

}  // namespace

const IntegratorKind& integrator_kind(Integrator value) {
  for (const IntegratorKind& k : kIntegratorTable)
    if (k.value == value) return k;
  throw InputError("simulate: integrator " + std::to_string(static_cast<int>(value)) +
                   " has no implementation");
}

}  // namespace mssfem::mss::detail
