#pragma once
/// Reads exo_sim's ground-truth CSV (sim::GroundTruthLog: a header line, then one row per
/// sample) into columns by name, for process tests that check what the drives really did.
/// A torn last row (the simulator was killed mid-write) is skipped.

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace exo::test {

class GroundTruthCsv {
 public:
  explicit GroundTruthCsv(const std::string& path) {
    std::ifstream in(path);
    std::string line;
    if (!std::getline(in, line)) return;
    std::vector<std::string> names = split(line);
    columns_.resize(names.size());
    for (std::size_t i = 0; i < names.size(); ++i) index_[names[i]] = i;
    while (std::getline(in, line)) {
      const std::vector<std::string> cells = split(line);
      if (cells.size() != names.size()) continue;
      // strtod, not stod: stod throws on a subnormal value (2.47e-323, a torque decaying to
      // zero), which silently dropped those rows.
      std::vector<double> row(cells.size());
      bool whole = true;
      for (std::size_t i = 0; i < cells.size() && whole; ++i) {
        char* end = nullptr;
        row[i] = std::strtod(cells[i].c_str(), &end);
        whole = end != cells[i].c_str() && *end == '\0';  // a cell cut short: skip the row
      }
      if (!whole) continue;
      for (std::size_t i = 0; i < cells.size(); ++i) columns_[i].push_back(row[i]);
    }
  }

  std::size_t rows() const { return columns_.empty() ? 0 : columns_[0].size(); }
  bool has(const std::string& name) const { return index_.count(name) != 0; }
  /// The column; empty when there is no such column.
  const std::vector<double>& column(const std::string& name) const {
    static const std::vector<double> none;
    auto it = index_.find(name);
    return it == index_.end() ? none : columns_[it->second];
  }

 private:
  static std::vector<std::string> split(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) out.push_back(cell);
    return out;
  }
  std::map<std::string, std::size_t> index_;
  std::vector<std::vector<double>> columns_;
};

}  // namespace exo::test
