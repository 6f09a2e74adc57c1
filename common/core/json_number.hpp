#pragma once
/// One way to write a double into the JSON lines the services and tools emit (exo_monitor's
/// --json, exo_learner's progress file): nine significant digits, enough for every figure a
/// sensor or a cost carries, and `null` for NaN and infinities, which JSON has no word for.

#include <cmath>
#include <cstdio>
#include <string>

namespace exo {

inline std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace exo
