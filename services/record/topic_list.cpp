#include "topic_list.hpp"

#include <algorithm>

namespace exo::record {

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string item;
  for (const char c : text + ",") {
    if (c == ',') {
      if (!item.empty()) out.push_back(item);
      item.clear();
    } else if (c != ' ' && c != '\t') {
      item += c;
    }
  }
  return out;
}

std::vector<const monitor::TopicInfo*> parse_topics(const std::vector<std::string>& names,
                                                    const std::string& file,
                                                    const std::string& key) {
  std::vector<const monitor::TopicInfo*> out;
  for (const std::string& n : names) {
    const monitor::TopicInfo* t = monitor::find_topic(n);
    if (t == nullptr) {
      std::string known;
      for (const monitor::TopicInfo& k : monitor::known_topics())
        known += std::string(" ") + k.name;
      throw config::ConfigError(file, key, "'" + n + "' is not a topic of the system:" + known);
    }
    if (std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  }
  if (out.empty()) throw config::ConfigError(file, key, "names no topic");
  return out;
}

}  // namespace exo::record
