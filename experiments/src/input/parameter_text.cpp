#include "input/parameter_text.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>

#include "mssfem/mesh/error.hpp"

namespace mssfem::experiments::detail {

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) {
    const auto b = item.find_first_not_of(" \t"), e = item.find_last_not_of(" \t");
    if (b != std::string::npos) out.push_back(item.substr(b, e - b + 1));
  }
  return out;
}

Eigen::VectorXd numbers(const std::string& text, const std::string& key, int count) {
  const auto parts = split(text, ',');
  Eigen::VectorXd v(count);
  bool ok = static_cast<int>(parts.size()) == count;
  for (int i = 0; ok && i < count; ++i) {
    size_t used = 0;
    try {
      v(i) = std::stod(parts[static_cast<size_t>(i)], &used);
    } catch (...) {
      used = 0;
    }
    ok = used == parts[static_cast<size_t>(i)].size() && std::isfinite(v(i));
  }
  if (!ok)
    throw InputError("parameter '" + key + "' = '" + text + "': expected " + std::to_string(count) +
                     " finite numbers separated by commas");
  return v;
}

std::string file_name(const std::string& text, const std::string& key) {
  const auto allowed = [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '+' ||
           c == '-';
  };
  const bool ok = !text.empty() && text.size() <= 100 && text.front() != '.' &&
                  text.front() != '-' && std::all_of(text.begin(), text.end(), allowed);
  if (!ok) {
    const std::string shown = text.size() > 40 ? text.substr(0, 40) + "... (" +
                                                     std::to_string(text.size()) + " characters)"
                                               : text;
    throw InputError(key + " = '" + shown +
                     "': must be a file name of 1 to 100 characters A-Z a-z 0-9 . _ + -, not "
                     "starting with '.' or '-'");
  }
  return text;
}

Eigen::Vector3d vec3(const std::string& text, const std::string& key) {
  return numbers(text, key, 3);
}

}  // namespace mssfem::experiments::detail
