#include "config/config.hpp"

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <vector>

namespace exo::config {

ConfigError::ConfigError(std::string file, std::string key_path, std::string problem)
    : std::runtime_error("config error: " + file + ": " + key_path + ": " + problem),
      file_(std::move(file)),
      key_path_(std::move(key_path)),
      problem_(std::move(problem)) {}

namespace detail {
const std::string& Tracker::file_of(const std::string& path) const {
  // The value's own path or one of its parents (a whole section from the site file).
  for (std::string p = path;;) {
    if (from_site.count(p) != 0) return site_file;
    const auto cut = p.find_last_of(".[");
    if (cut == std::string::npos || cut == 0) return file;
    p.resize(cut);
  }
}

std::string join(std::string_view parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  if (!key.empty() && key.front() == '[') return std::string(parent) + std::string(key);
  return std::string(parent) + "." + std::string(key);
}
}  // namespace detail

Node::Node(YAML::Node node, std::string path, std::shared_ptr<detail::Tracker> tracker)
    : node_(std::move(node)), path_(std::move(path)), tracker_(std::move(tracker)) {}

bool Node::has(std::string_view key) const {
  if (!node_.IsMap()) return false;
  const YAML::Node value = node_[std::string(key)];
  return value.IsDefined() && !value.IsNull();
}

void Node::fail(std::string_view key, const std::string& problem) const {
  const std::string path = detail::join(path_, key);
  throw ConfigError(tracker_->file_of(path), path, problem);
}

void Node::mark(std::string_view key) const { tracker_->consumed.insert(detail::join(path_, key)); }

namespace {

// Edits (insert, delete, substitute) from a to b: to tell a misspelt key from a missing one.
std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string Node::first_unread_key() const {
  if (!node_.IsMap()) return "";
  for (const auto& entry : node_) {
    const std::string key = entry.first.as<std::string>("");
    if (!key.empty() && tracker_->consumed.count(detail::join(path_, key)) == 0) return key;
  }
  return "";
}

YAML::Node Node::require(std::string_view key) const {
  // Keys like "name[3]" address list items already resolved by the caller.
  if (!node_.IsMap()) {
    throw ConfigError(tracker_->file_of(path_), path_.empty() ? "<document>" : path_,
                      "expected a map");
  }
  const YAML::Node value = node_[std::string(key)];
  if (!value.IsDefined() || value.IsNull()) {
    // A required key that is missing beside an unknown one spelt almost like it: the unknown
    // key is the mistake, and it is what the error names (as an unknown key anywhere else).
    for (const auto& entry : node_) {
      const std::string other = entry.first.as<std::string>("");
      if (other.empty() || tracker_->consumed.count(detail::join(path_, other)) != 0) continue;
      if (edit_distance(other, key) <= std::max<std::size_t>(2, key.size() / 4)) {
        fail(other, "unknown key (did you mean '" + std::string(key) + "'? it is required)");
      }
    }
    fail(key, "required key is missing");
  }
  mark(key);
  return value;
}

std::string Node::scalar_text(std::string_view key, const YAML::Node& value) const {
  if (!value.IsScalar()) {
    fail(key, value.IsMap() ? "expected a single value, got a map"
                            : "expected a single value, got a list");
  }
  return value.Scalar();
}

Node Node::child(std::string_view key) const {
  const YAML::Node value = require(key);
  if (!value.IsMap()) fail(key, "expected a map of keys");
  return Node(value, detail::join(path_, key), tracker_);
}

std::optional<Node> Node::child_if(std::string_view key) const {
  if (!has(key)) {
    if (node_.IsMap() && node_[std::string(key)].IsDefined()) mark(key);  // `key:` with no value
    return std::nullopt;
  }
  return child(key);
}

std::vector<Node> Node::children(std::string_view key, std::size_t min_len,
                                 std::size_t max_len) const {
  const YAML::Node seq = require(key);
  if (!seq.IsSequence()) fail(key, "expected a list");
  if (seq.size() < min_len || seq.size() > max_len) {
    fail(key, "list has " + std::to_string(seq.size()) + " entries, expected " +
                  std::to_string(min_len) + " to " + std::to_string(max_len));
  }
  std::vector<Node> out;
  out.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item = detail::join(path_, key) + "[" + std::to_string(i) + "]";
    if (!seq[i].IsMap()) {
      throw ConfigError(tracker_->file_of(item), item, "expected a map of keys");
    }
    tracker_->consumed.insert(item);
    out.emplace_back(seq[i], item, tracker_);
  }
  return out;
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> out;
  if (!node_.IsMap()) return out;
  for (const auto& kv : node_) out.push_back(kv.first.as<std::string>());
  return out;
}

YAML::Node Node::raw(std::string_view key) const {
  const YAML::Node value = require(key);
  tracker_->opaque.insert(detail::join(path_, key));
  return value;
}

Document::Document(YAML::Node root, std::shared_ptr<detail::Tracker> tracker)
    : root_(std::move(root)), tracker_(std::move(tracker)) {}

namespace {
Document parse(const std::string& text, const std::string& name,
               Document (*make)(YAML::Node, std::shared_ptr<detail::Tracker>)) {
  auto tracker = std::make_shared<detail::Tracker>();
  tracker->file = name;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name, "line " + std::to_string(e.mark.line + 1), "bad YAML syntax: " + e.msg);
  }
  if (root.IsNull() || !root.IsDefined()) root = YAML::Node(YAML::NodeType::Map);
  if (!root.IsMap()) throw ConfigError(name, "<document>", "expected a map of keys at the top");
  return make(root, tracker);
}
}  // namespace

Document Document::from_string(const std::string& text, const std::string& name) {
  return parse(text, name, [](YAML::Node r, std::shared_ptr<detail::Tracker> t) {
    return Document(std::move(r), std::move(t));
  });
}

namespace {

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    throw ConfigError(path, "<file>", std::string("cannot read file: ") + std::strerror(errno));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ConfigError(path, "<file>", "cannot read file");
  return buffer.str();
}

std::string yaml_text(const YAML::Node& n) {
  YAML::Emitter out;
  out << YAML::Flow << n;
  return out.c_str();
}

const std::string kCommandLine = "<command line>";

// Takes the site file's map `site` into `own` (the service file's map at `path`): keys `own`
// lacks are copied and recorded as the site's; maps present in both are merged key by key;
// any other value present in both must be the same.
void merge_site(YAML::Node own, const YAML::Node& site, const std::string& path,
                detail::Tracker& tracker) {
  for (const auto& kv : site) {
    const std::string key = kv.first.as<std::string>("");
    const std::string full = detail::join(path, key);
    YAML::Node mine = own[key];
    if (!mine.IsDefined() || mine.IsNull()) {
      own[key] = YAML::Clone(kv.second);
      tracker.from_site.insert(full);
    } else if (mine.IsMap() && kv.second.IsMap()) {
      merge_site(mine, kv.second, full, tracker);
    } else if (yaml_text(mine) != yaml_text(kv.second)) {
      throw ConfigError(tracker.file, full,
                        "is " + yaml_text(mine) + " here and " + yaml_text(kv.second) +
                            " in the site file " + tracker.site_file +
                            ": a shared value is set in one place (remove it here)");
    }
  }
}

}  // namespace

Document Document::load_file(const std::string& path) {
  Document doc = from_string(read_text(path), path);
  if (!doc.root_["site"].IsDefined()) return doc;
  const Node root = doc.root();
  const std::string site_path = resolve_path(root, root.get<std::string>("site"));
  if (site_path.empty()) root.fail("site", "names no file");
  doc.add_site(site_path, "site");
  return doc;
}

void Document::add_site(const std::string& site_path, const std::string& named_by) {
  // Named by an option (--site) the command line is at fault, not the file.
  const std::string& by = named_by.rfind("--", 0) == 0 ? kCommandLine : tracker_->file;
  if (!tracker_->site_file.empty()) {
    throw ConfigError(by, named_by,
                      "a second site file ('" + site_path + "' after '" + tracker_->site_file +
                          "'): one site file per service");
  }
  std::string text;
  try {
    text = read_text(site_path);
  } catch (const ConfigError& e) {
    throw ConfigError(by, named_by, "'" + site_path + "': " + e.problem());
  }
  const Document site = from_string(text, site_path);
  if (site.root_["site"].IsDefined()) {
    throw ConfigError(site_path, "site", "a site file does not name another site file");
  }
  tracker_->site_file = site_path;
  merge_site(root_, site.root_, "", *tracker_);
}

Document Document::empty(const std::string& name) { return from_string("", name); }

Node Document::root() const { return Node(root_, "", tracker_); }

void Document::check_unread(const YAML::Node& node, const std::string& path) const {
  if (tracker_->opaque.count(path) != 0) return;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      const std::string key = kv.first.as<std::string>();
      const std::string full = detail::join(path, key);
      if (tracker_->consumed.count(full) == 0 && tracker_->opaque.count(full) == 0) {
        throw ConfigError(tracker_->file_of(full), full, "unknown key");
      }
      check_unread(kv.second, full);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      check_unread(node[i], path + "[" + std::to_string(i) + "]");
    }
  }
}

void Document::finish() const { check_unread(root_, ""); }

std::string resolve_path(const Node& node, const std::string& path) {
  if (path.empty() || path.front() == '/') return path;
  const std::string& file = node.file();
  if (file.empty() || file.front() == '<') return path;
  const auto slash = file.rfind('/');
  if (slash == std::string::npos) return path;
  return file.substr(0, slash + 1) + path;
}

}  // namespace exo::config
