#pragma once
// The registry every driver reads (models/include/mssfem/models/registry.hpp): the built-in
// models of model_list.cpp in their listed order, plus whatever a program or a test adds.
#include <string>
#include <vector>

#include "mssfem/models/registry.hpp"

namespace mssfem::registry {

models::Registry& model_registry();

/// `mssfem models`: one line per registered model: name, description, the options it reads.
std::string models_table();

/// Throws InputError naming each unknown model and listing the registered ones.
void check_models(const std::vector<std::string>& names, const std::string& what);

}  // namespace mssfem::registry
