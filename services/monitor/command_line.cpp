#include "command_line.hpp"

#include <cmath>
#include <cstdlib>

#include "config/config.hpp"

namespace exo::monitor {

double number_option(const std::map<std::string, std::string>& options, const std::string& key,
                     double fallback, double lo, double hi, bool whole, const std::string& what) {
  const auto it = options.find(key);
  if (it == options.end()) return fallback;
  char* end = nullptr;
  const double v = std::strtod(it->second.c_str(), &end);
  if (end == it->second.c_str() || *end != '\0' || !std::isfinite(v) || v < lo || v > hi ||
      (whole && v != std::floor(v))) {
    throw config::ConfigError("<command line>", "--" + key, "'" + it->second + "' is not " + what);
  }
  return v;
}

}  // namespace exo::monitor
