#pragma once
// Umbrella header of the mass-spring library (model.md): springs, corrective forces, the force
// model interface, zero-energy modes, static and dynamic solvers.
#include "mssfem/mss/corrective.hpp"
#include "mssfem/mss/dynamics.hpp"
#include "mssfem/mss/explicit_stepper.hpp"
#include "mssfem/mss/force_model.hpp"
#include "mssfem/mss/modes.hpp"
#include "mssfem/mss/reduced.hpp"
#include "mssfem/mss/springs.hpp"
#include "mssfem/mss/static_solver.hpp"
