#pragma once
// A model's own options, declared once in its registry entry (registry.hpp): a name, a kind (one of
// a table of keywords, an integer or a real number in a range), a default and a one-line help. The
// command line's --<name>, the key <prm_key> of the parameter files, the Python keyword and the
// JSON field <field()> all come from the declaration, and a study hands the resolved values to
// every model as ModelSettings: adding an option to a model is one declaration in its entry and
// the line of its factory that reads it.
//
//   const ModelOption& mc_base_option() {  // once, beside the entry
//     static const ModelOption o = choice_option("mc-base", "Mss-mc base", "The spring brick ...",
//                                                kMcBases, McBase::springs_volume);
//     return o;
//   }
//   McBase b = settings.get<McBase>(mc_base_option());  // in the factory
#include <map>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <utility>
#include <vector>

#include "mssfem/mesh/choices.hpp"

namespace mssfem::models {

struct ModelOption {
  enum class Kind { choice, integer, real };
  std::string name;     ///< "mc-base": the command-line flag --mc-base
  std::string prm_key;  ///< "Mss-mc base": the key in the parameter files (run: Study section)
  std::string help;     ///< one line
  Kind kind = Kind::choice;
  /// choice: every keyword and the enum value it names (an alias after its canonical keyword)
  /// with its help, in the table's order.
  struct Keyword {
    std::string name, help;
    int value = 0;
  };
  std::vector<Keyword> keywords;
  double min = 0, max = 0;   ///< integer, real: the admissible range, bounds included
  double default_value = 0;  ///< a choice's enum value, an integer or a real

  /// The Python keyword and the JSON field: name with '-' as '_' ("mc_base").
  std::string field() const;
  /// The value a text names (a keyword, or a number in the range). InputError naming `what` (the
  /// flag, key or keyword that gave it), the text and the admissible values.
  double parse(const std::string& text, const std::string& what) const;
  /// The text of a value: its canonical keyword, or the number.
  std::string text(double value) const;
  /// "springs-volume, baudet" (choices) or "5 to 6" (numbers), for help and messages.
  std::string admissible() const;
  /// Keywords only (choice): every keyword, canonical ones and aliases, in order.
  std::vector<std::string> keyword_names() const;
};

/// A choice among the keywords of an enumerated option's table (mesh/choices.hpp).
template <class E>
ModelOption choice_option(std::string name, std::string prm_key, std::string help,
                          const Choices<E>& table, E default_value) {
  ModelOption o;
  o.name = std::move(name);
  o.prm_key = std::move(prm_key);
  o.help = std::move(help);
  o.kind = ModelOption::Kind::choice;
  for (const auto& c : table) o.keywords.push_back({c.name, c.help, static_cast<int>(c.value)});
  o.default_value = static_cast<int>(default_value);
  return o;
}
ModelOption integer_option(std::string name, std::string prm_key, std::string help, long min,
                           long max, long default_value);
ModelOption real_option(std::string name, std::string prm_key, std::string help, double min,
                        double max, double default_value);

/// The values of the model options a study sets; an option not set reads as its declaration's
/// default. Each model reads the options its entry declares.
class ModelSettings {
 public:
  /// Throws InputError (naming the option) for a value outside its choices or range.
  void set(const ModelOption& option, double value);
  /// set(option, option.parse(text, "--" + name)).
  void set_text(const ModelOption& option, const std::string& text);
  template <class E>
  void set(const ModelOption& option, E value) {
    set(option, static_cast<double>(static_cast<int>(value)));
  }
  bool is_set(const ModelOption& option) const { return values_.count(option.name) > 0; }
  double value(const ModelOption& option) const;
  template <class E>
  E get(const ModelOption& option) const {
    return static_cast<E>(static_cast<int>(value(option)));
  }
  long integer(const ModelOption& option) const { return static_cast<long>(value(option)); }
  /// {field: text} of each option (the records' and Python's form).
  nlohmann::json json(const std::vector<ModelOption>& options) const;

 private:
  std::map<std::string, double> values_;  ///< by option name
};

}  // namespace mssfem::models
