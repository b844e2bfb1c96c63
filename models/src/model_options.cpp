// Model options (model_options.hpp).
#include "mssfem/models/model_options.hpp"

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include "mssfem/mesh/error.hpp"

namespace mssfem::models {
namespace {

std::string number(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

ModelOption numeric_option(std::string name, std::string prm_key, std::string help,
                           ModelOption::Kind kind, double min, double max, double default_value) {
  ModelOption o;
  o.name = std::move(name);
  o.prm_key = std::move(prm_key);
  o.help = std::move(help);
  o.kind = kind;
  o.min = min;
  o.max = max;
  o.default_value = default_value;
  return o;
}

}  // namespace

ModelOption integer_option(std::string name, std::string prm_key, std::string help, long min,
                           long max, long default_value) {
  return numeric_option(std::move(name), std::move(prm_key), std::move(help),
                        ModelOption::Kind::integer, static_cast<double>(min),
                        static_cast<double>(max), static_cast<double>(default_value));
}

ModelOption real_option(std::string name, std::string prm_key, std::string help, double min,
                        double max, double default_value) {
  return numeric_option(std::move(name), std::move(prm_key), std::move(help),
                        ModelOption::Kind::real, min, max, default_value);
}

std::string ModelOption::field() const {
  std::string f = name;
  for (char& c : f)
    if (c == '-') c = '_';
  return f;
}

std::vector<std::string> ModelOption::keyword_names() const {
  std::vector<std::string> out;
  for (const auto& k : keywords) out.push_back(k.name);
  return out;
}

std::string ModelOption::admissible() const {
  if (kind != Kind::choice) return number(min) + " to " + number(max);
  std::string out;
  for (const auto& k : keywords) out += (out.empty() ? "" : ", ") + k.name;
  return out;
}

double ModelOption::parse(const std::string& text, const std::string& what) const {
  if (kind == Kind::choice) {
    for (const auto& k : keywords)
      if (k.name == text) return k.value;
    throw InputError(what + " '" + text + "' is unknown; expected " + admissible());
  }
  double v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  const bool whole = r.ec == std::errc() && r.ptr == text.data() + text.size();
  if (!whole || !std::isfinite(v) || (kind == Kind::integer && v != std::floor(v)) ||
      !(v >= min && v <= max))
    throw InputError(what + " '" + text + "': must be " +
                     (kind == Kind::integer ? "an integer" : "a number") + " from " + admissible());
  return v;
}

std::string ModelOption::text(double value) const {
  if (kind != Kind::choice) return number(value);
  for (const auto& k : keywords)
    if (k.value == static_cast<int>(value)) return k.name;
  return "?";
}

void ModelSettings::set(const ModelOption& option, double value) {
  bool ok = std::isfinite(value);
  if (option.kind == ModelOption::Kind::choice) {
    ok = false;
    for (const auto& k : option.keywords) ok = ok || k.value == static_cast<int>(value);
  } else {
    ok = ok && value >= option.min && value <= option.max &&
         (option.kind == ModelOption::Kind::real || value == std::floor(value));
  }
  if (!ok)
    throw InputError("model option " + option.name + " = " + number(value) + ": must be " +
                     option.admissible());
  values_[option.name] = value;
}

void ModelSettings::set_text(const ModelOption& option, const std::string& text) {
  set(option, option.parse(text, "--" + option.name));
}

double ModelSettings::value(const ModelOption& option) const {
  const auto it = values_.find(option.name);
  return it == values_.end() ? option.default_value : it->second;
}

nlohmann::json ModelSettings::json(const std::vector<ModelOption>& options) const {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& o : options) {
    const double v = value(o);
    if (o.kind == ModelOption::Kind::choice)
      j[o.field()] = o.text(v);
    else if (o.kind == ModelOption::Kind::integer)
      j[o.field()] = static_cast<long>(v);
    else
      j[o.field()] = v;
  }
  return j;
}

}  // namespace mssfem::models
