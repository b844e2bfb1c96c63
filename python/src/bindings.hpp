#pragma once
// The parts of the Python module mssfem._mssfem, one function per source file.
#include <pybind11/pybind11.h>

#include <string>

#include "mssfem/models/registry.hpp"

namespace mssfem::python {

void bind_problem(pybind11::module_& m);   ///< bind_problem.cpp: mssfem.Problem
void bind_dynamics(pybind11::module_& m);  ///< bind_dynamics.cpp: simulate, modes, transient

/// The study options a model reads (ModelSettings) from their command-line names.
models::ModelSettings settings(const std::string& corrective, const std::string& mc_base);

}  // namespace mssfem::python
