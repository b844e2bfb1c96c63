#pragma once
// What the registry entries of the two spring models that mss::make_model builds share
// (baudet.cpp, vangelder.cpp).
#include <string>

#include "mssfem/models/registry.hpp"

namespace mssfem::models::detail {

/// The mss options of a spring model of `kind` from the settings: Baudet reads the corrective
/// rule and the negative-stiffness policy, Van Gelder the tetrahedra per brick.
mss::ModelOptions spring_model_options(mss::ModelKind kind, const ModelSettings& s);

/// An entry named `name` whose make and brick_model build the model of `kind` from the problem
/// (mss::make_model(problem, ...) and mss::make_brick_model(problem, bricks, ...), so that the
/// Baudet rule `applied` carries the problem's F_i in every use); static solves take the
/// registry's default (make, then the problem's loads and Dirichlet sets).
ModelEntry spring_model_entry(const std::string& name, mss::ModelKind kind);

}  // namespace mssfem::models::detail
