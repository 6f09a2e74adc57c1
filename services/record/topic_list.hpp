#pragma once
/// "exo/SensorFrame,GaitPhase,..." (or a YAML list) to the system's topics, for exo_record and
/// exo_replay. Throws config::ConfigError naming `key` and the unknown name.

#include <string>
#include <vector>

#include "config/config.hpp"
#include "topic_tap.hpp"

namespace exo::record {

std::vector<const monitor::TopicInfo*> parse_topics(const std::vector<std::string>& names,
                                                    const std::string& file,
                                                    const std::string& key);
/// Splits "a,b , c" at commas, without blanks.
std::vector<std::string> split_list(const std::string& text);

}  // namespace exo::record
