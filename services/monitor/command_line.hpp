#pragma once
/// Number-valued command-line options of exo_monitor, exo_record and exo_replay (--duration,
/// --count, --rate ...), checked one way: a bad value is a configuration error naming the
/// option, as a bad key in the YAML file is.

#include <map>
#include <string>

namespace exo::monitor {

/// The value of --`key` in `options` (`fallback` when absent). It must be a finite number in
/// [lo, hi], and a whole one when `whole`; otherwise config::ConfigError on "--key" saying the
/// value is not `what`.
double number_option(const std::map<std::string, std::string>& options, const std::string& key,
                     double fallback, double lo, double hi, bool whole, const std::string& what);

}  // namespace exo::monitor
