#pragma once
// The parts of the Python module mssfem._mssfem, one function per source file.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <string>
#include <vector>

#include "mssfem/models/registry.hpp"

namespace mssfem::python {

void bind_problem(pybind11::module_& m);   ///< bind_problem.cpp: mssfem.Problem
void bind_dynamics(pybind11::module_& m);  ///< bind_dynamics.cpp: simulate, modes, transient

/// #frames x N x 3 from a list of flat 3N (node-major) vectors (bind_dynamics.cpp).
pybind11::array_t<double> frames(const std::vector<Eigen::VectorXd>& u, int num_nodes);

/// The model options of a call's keywords (corrective=, mc_base=, ...: ModelOption::field()):
/// InputError naming `function` for a keyword that is no model option or a value it refuses.
models::ModelSettings settings(const pybind11::kwargs& options, const std::string& function);

}  // namespace mssfem::python
