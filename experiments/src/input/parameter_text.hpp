// Parsing of the text values of parameter-file entries (lists, vectors), shared by the study
// (parameters.cpp) and simulate (simulate_parameters.cpp) readers.
#pragma once
#include <Eigen/Core>
#include <string>
#include <vector>

namespace mssfem::experiments::detail {

/// The items of s between separators, trimmed of blanks; empty items dropped.
std::vector<std::string> split(const std::string& s, char sep);

/// Exactly `count` finite numbers separated by commas; InputError naming `key` otherwise.
Eigen::VectorXd numbers(const std::string& text, const std::string& key, int count);

/// `text` as a name that becomes one file or folder name inside --out: 1 to 100 characters of
/// [A-Za-z0-9._+-], not starting with '.' or '-' (so no path separator, no "..", no hidden
/// file); InputError naming `key` otherwise.
std::string file_name(const std::string& text, const std::string& key);

/// Three finite numbers "a, b, c"; InputError naming `key` otherwise.
Eigen::Vector3d vec3(const std::string& text, const std::string& key);

}  // namespace mssfem::experiments::detail
