#pragma once
// What the registry entries of the two spring models that mss::make_model builds share
// (baudet.cpp, vangelder.cpp).
#include <functional>
#include <string>

#include "mssfem/models/registry.hpp"

namespace mssfem::models::detail {

/// The mss options a spring model's entry reads from its settings (its own option declarations).
using SpringOptions = std::function<mss::ModelOptions(const ModelSettings&)>;

/// An entry named `name` whose make and brick_model build the model the options describe from
/// the problem (mss::make_model(problem, ...) and mss::make_brick_model(problem, bricks, ...), so
/// that the Baudet rule `applied` carries the problem's F_i in every use); static solves take the
/// registry's default (make, then the problem's loads and Dirichlet sets).
ModelEntry spring_model_entry(const std::string& name, SpringOptions options);

}  // namespace mssfem::models::detail
