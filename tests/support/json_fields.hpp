#pragma once
/// Reading the flat JSON lines the tools print (exo_monitor --json, exo_record's summary,
/// demo.sh's stream) in process tests, without a JSON library: a field's number, and the
/// non-empty lines of an output.

#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

namespace exo::test {

// The number after "key": in `line`, searched from `from` (NAN when absent, null or not a
// number).
inline double json_number(const std::string& line, const std::string& key, std::size_t from = 0) {
  const std::size_t at = line.find("\"" + key + "\":", from);
  if (at == std::string::npos) return NAN;
  const char* p = line.c_str() + at + key.size() + 3;
  char* end = nullptr;
  const double v = std::strtod(p, &end);
  return end == p ? NAN : v;
}

// The non-empty lines of `text`.
inline std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

}  // namespace exo::test
