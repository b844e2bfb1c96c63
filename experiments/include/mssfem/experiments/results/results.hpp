#pragma once
// Result files: CSV tables and a JSON record of every input, the model, the resolution, the
// versions and the git commit. Every file is written to a temporary and renamed into place.
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

namespace mssfem::experiments {

/// A CSV table with a fixed header; numbers are written in their shortest round-trip form so that a
/// rerun with the same inputs gives a byte-identical file.
class CsvTable {
 public:
  using Cell = std::variant<std::string, double, long long>;
  explicit CsvTable(std::vector<std::string> columns);
  void add(std::vector<Cell> row);  ///< throws std::logic_error if the width differs
  const std::vector<std::string>& columns() const { return columns_; }
  size_t rows() const { return rows_.size(); }
  const std::vector<Cell>& row(size_t r) const { return rows_.at(r); }
  std::string str() const;
  void write(const std::string& path) const;

 private:
  std::vector<std::string> columns_;
  std::vector<std::vector<Cell>> rows_;
};

/// The commit this binary was built from ("<sha>[-dirty]").
std::string commit_id();

/// A JSON record with "study", "commit", "versions" filled; callers add "inputs" and outputs.
nlohmann::json run_record(const std::string& study);
void write_json(const std::string& path, const nlohmann::json& j);

/// Shortest round-trip representation of a double, for file names and labels.
std::string format_number(double v);

}  // namespace mssfem::experiments
