#pragma once
// The table of an enumerated option: every keyword of the option, the value it names and a
// one-line help, in one place. The command line (CLI11's IsMember), the parameter files (deal.II's
// Patterns::Selection), Python and the JSON records all read the table, so that past the edge where
// text is parsed no code compares option strings.
//
//   inline constexpr Choice<CorrectiveRule> kCorrectiveRuleChoices[] = {
//       {CorrectiveRule::deformation, "deformation", "F_i from the brick's deformation"}, ...};
//   inline constexpr Choices<CorrectiveRule> kCorrectiveRules{"corrective rule",
//                                                             kCorrectiveRuleChoices};
//   kCorrectiveRules.parse("trace");    // CorrectiveRule::trace, or InputError naming the choices
//   kCorrectiveRules.name(rule);        // "trace"
//   kCorrectiveRules.pattern();         // "deformation|trace|applied|none"
//
// A value may have several keywords (an alias after the canonical one): name() gives the first.
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "mssfem/mesh/error.hpp"

namespace mssfem {

/// One keyword of an enumerated option.
template <class E>
struct Choice {
  E value;
  const char* name;  ///< the keyword (command-line value, .prm selection, Python string, JSON)
  const char* help;  ///< one line, shown by --help and the annotated parameter files
};

template <class E>
class Choices {
 public:
  /// `what` names the option in messages ("corrective rule"); the table must outlive this.
  template <std::size_t N>
  constexpr Choices(const char* what, const Choice<E> (&table)[N])
      : what_(what), table_(table), size_(N) {}

  const char* what() const { return what_; }
  const Choice<E>* begin() const { return table_; }
  const Choice<E>* end() const { return table_ + size_; }
  std::size_t size() const { return size_; }

  /// The value a keyword names; InputError "<what> '<name>' is unknown; expected a, b or c".
  E parse(std::string_view name) const {
    for (const auto& c : *this)
      if (name == c.name) return c.value;
    throw InputError(std::string(what_) + " '" + std::string(name) + "' is unknown; expected " +
                     list(", ", " or "));
  }
  bool contains(std::string_view name) const {
    for (const auto& c : *this)
      if (name == c.name) return true;
    return false;
  }
  /// The canonical (first) keyword of a value; "?" for a value the table does not list.
  const char* name(E value) const {
    for (const auto& c : *this)
      if (c.value == value) return c.name;
    return "?";
  }
  /// Every keyword, in the table's order.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& c : *this) out.emplace_back(c.name);
    return out;
  }
  /// "a|b|c": a deal.II Patterns::Selection.
  std::string pattern() const { return list("|", "|"); }
  /// "a, b or c" (messages).
  std::string list(const char* sep = ", ", const char* last = " or ") const {
    std::string out;
    for (std::size_t i = 0; i < size_; ++i)
      out += std::string(i == 0 ? "" : (i + 1 == size_ ? last : sep)) + table_[i].name;
    return out;
  }
  /// "a: help; b: help" (the documentation of a parameter or an option).
  std::string help() const {
    std::string out;
    for (const auto& c : *this)
      out += std::string(out.empty() ? "" : "; ") + c.name + ": " + c.help;
    return out;
  }

 private:
  const char* what_;
  const Choice<E>* table_;
  std::size_t size_;
};

}  // namespace mssfem
