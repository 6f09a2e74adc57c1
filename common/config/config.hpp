#pragma once
/// YAML configuration loaded into typed structs with validation.
///
/// Every struct has a `static T from_config(const config::Node&)` that reads its keys through a
/// `Node`. A Node remembers which keys were read; `Document::finish()` then rejects every key
/// that nobody read, at any depth, so a misspelt key is an error and not a silent default.
/// All errors are `ConfigError`, whose what() is the one line
///   `config error: <file>: <key.path>: <what is wrong>`
/// that the service skeleton prints before exiting with code 2.
/// Not real-time safe: used in configure() only.

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace exo::config {

/// A bad configuration: names the file, the key path and what is wrong.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string key_path, std::string problem);
  const std::string& file() const { return file_; }
  const std::string& key_path() const { return key_path_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  std::string key_path_;
  std::string problem_;
};

namespace detail {
struct Tracker {
  std::string file;
  std::set<std::string> consumed;  // full key paths that were read
  std::set<std::string> opaque;    // paths read whole (their children are not checked)
  // Key paths whose value came from the site file (`site:`), and that file: an error about
  // such a key names the file the value is written in.
  std::set<std::string> from_site;
  std::string site_file;
  /// The file that holds the value at `path`.
  const std::string& file_of(const std::string& path) const;
};
std::string join(std::string_view parent, std::string_view key);
}  // namespace detail

/// One enumerator of a key that takes a fixed set of names.
template <typename E>
struct EnumName {
  std::string_view name;
  E value;
};

/// A map node of the document with its key path. Cheap to copy.
class Node {
 public:
  Node(YAML::Node node, std::string path, std::shared_ptr<detail::Tracker> tracker);

  const std::string& path() const { return path_; }
  const std::string& file() const { return tracker_->file; }
  bool has(std::string_view key) const;

  /// Required scalar. Throws ConfigError when missing or of the wrong type.
  template <typename T>
  T get(std::string_view key) const {
    return convert<T>(key, require(key));
  }
  /// Optional scalar with a default.
  template <typename T>
  T get_or(std::string_view key, T fallback) const {
    if (!has(key)) return fallback;
    return convert<T>(key, require(key));
  }
  /// Required number inside [lo, hi].
  template <typename T>
  T get_in(std::string_view key, T lo, T hi) const {
    return check_range(key, get<T>(key), lo, hi);
  }
  /// Optional number inside [lo, hi], with a default (which must itself be in range).
  template <typename T>
  T get_or_in(std::string_view key, T fallback, T lo, T hi) const {
    return check_range(key, get_or<T>(key, fallback), lo, hi);
  }
  /// A key whose value is one of a fixed set of names.
  template <typename E>
  E get_enum(std::string_view key, std::initializer_list<EnumName<E>> names) const {
    return enum_of(key, get<std::string>(key), names);
  }
  template <typename E>
  E get_enum_or(std::string_view key, E fallback, std::initializer_list<EnumName<E>> names) const {
    if (!has(key)) return fallback;
    return get_enum(key, names);
  }
  /// Required list of scalars, with its length in [min_len, max_len].
  template <typename T>
  std::vector<T> get_list(std::string_view key, std::size_t min_len = 0,
                          std::size_t max_len = std::numeric_limits<std::size_t>::max()) const;

  /// Required nested map.
  Node child(std::string_view key) const;
  /// Nested map if present.
  std::optional<Node> child_if(std::string_view key) const;
  /// A sequence of maps (e.g. a list of drives), with its length in [min_len, max_len].
  std::vector<Node> children(std::string_view key, std::size_t min_len = 0,
                             std::size_t max_len = std::numeric_limits<std::size_t>::max()) const;
  /// The first key of this map that nothing has read yet ("" when none). At start-up, with the
  /// common sections read, a top-level one is most likely misspelt: errors about a missing
  /// required value name it.
  std::string first_unread_key() const;
  /// Keys of this map in document order (for maps keyed by name); marks none as read.
  std::vector<std::string> keys() const;
  /// The raw YAML of a key, read whole: its content is the caller's to check.
  YAML::Node raw(std::string_view key) const;

  /// Throws ConfigError for `key` (under this node) with the given problem.
  [[noreturn]] void fail(std::string_view key, const std::string& problem) const;

 private:
  YAML::Node require(std::string_view key) const;
  void mark(std::string_view key) const;
  template <typename T>
  T convert(std::string_view key, const YAML::Node& value) const;
  template <typename T>
  T check_range(std::string_view key, T value, T lo, T hi) const;
  template <typename E>
  E enum_of(std::string_view key, const std::string& text,
            std::initializer_list<EnumName<E>> names) const;
  std::string scalar_text(std::string_view key, const YAML::Node& value) const;

  YAML::Node node_;
  std::string path_;
  std::shared_ptr<detail::Tracker> tracker_;
};

/// A loaded document; the root Node plus the check for keys nobody read.
class Document {
 public:
  /// Reads and parses a file. Throws ConfigError if unreadable or not valid YAML.
  ///
  /// A top-level `site: FILE` (relative to this file) takes in the site file's keys, which
  /// every service of a host shares (dds.domain_id, dds.transport, log, rt, status ...): a key
  /// this file does not set takes the site file's value; one set in both must have the same
  /// value, or the load fails naming the key and both files (a shared value lives in one
  /// place). An error about a value from the site file names the site file.
  static Document load_file(const std::string& path);
  /// Parses text (tests; `name` stands in for the file name in errors).
  static Document from_string(const std::string& text, const std::string& name = "<string>");
  /// An empty document (no file given): every key takes its default.
  static Document empty(const std::string& name = "<defaults>");

  /// Takes in a site file as `site:` does (the runner's --site FILE, named `named_by` in
  /// errors). One site file per document: a second one is an error.
  void add_site(const std::string& site_path, const std::string& named_by);

  Node root() const;
  const std::string& file() const { return tracker_->file; }
  /// Throws ConfigError naming the first key (in document order) that was never read.
  void finish() const;

 private:
  Document(YAML::Node root, std::shared_ptr<detail::Tracker> tracker);
  void check_unread(const YAML::Node& node, const std::string& path) const;
  YAML::Node root_;
  std::shared_ptr<detail::Tracker> tracker_;
};

/// A path given in a config file, resolved against the directory of that file (absolute paths
/// and documents without a file stay as they are).
std::string resolve_path(const Node& node, const std::string& path);

/// Loads a struct from a whole file and rejects unknown keys.
template <typename T>
T load_file(const std::string& path) {
  Document doc = Document::load_file(path);
  T value = T::from_config(doc.root());
  doc.finish();
  return value;
}

// ---- implementation of the templates ----

template <typename T>
T Node::convert(std::string_view key, const YAML::Node& value) const {
  if constexpr (std::is_same_v<T, std::string>) {
    return scalar_text(key, value);
  } else if constexpr (std::is_same_v<T, bool>) {
    const std::string text = scalar_text(key, value);
    if (text == "true" || text == "True" || text == "yes" || text == "on") return true;
    if (text == "false" || text == "False" || text == "no" || text == "off") return false;
    fail(key, "expected true or false, got '" + text + "'");
  } else if constexpr (std::is_integral_v<T>) {
    const std::string text = scalar_text(key, value);
    std::size_t used = 0;
    long long parsed = 0;
    try {
      parsed = std::stoll(text, &used, 0);
    } catch (const std::exception&) {
      fail(key, "expected an integer, got '" + text + "'");
    }
    if (used != text.size()) fail(key, "expected an integer, got '" + text + "'");
    if (parsed < static_cast<long long>(std::numeric_limits<T>::min()) ||
        (parsed > 0 && static_cast<unsigned long long>(parsed) >
                           static_cast<unsigned long long>(std::numeric_limits<T>::max()))) {
      fail(key, "integer " + text + " does not fit the type");
    }
    return static_cast<T>(parsed);
  } else if constexpr (std::is_floating_point_v<T>) {
    const std::string text = scalar_text(key, value);
    if (text.find("nan") != std::string::npos || text.find("NaN") != std::string::npos ||
        text.find("inf") != std::string::npos || text.find("Inf") != std::string::npos) {
      fail(key, "expected a finite number, got '" + text + "'");
    }
    std::size_t used = 0;
    double parsed = 0;
    try {
      parsed = std::stod(text, &used);
    } catch (const std::exception&) {
      fail(key, "expected a number, got '" + text + "'");
    }
    if (used != text.size()) fail(key, "expected a number, got '" + text + "'");
    if (!std::isfinite(parsed)) fail(key, "expected a finite number, got '" + text + "'");
    return static_cast<T>(parsed);
  } else {
    static_assert(sizeof(T) == 0, "unsupported config value type");
  }
}

template <typename T>
T Node::check_range(std::string_view key, T value, T lo, T hi) const {
  if (value < lo || value > hi) {
    fail(key, "value " + std::to_string(value) + " is out of range [" + std::to_string(lo) + ", " +
                  std::to_string(hi) + "]");
  }
  return value;
}

template <typename E>
E Node::enum_of(std::string_view key, const std::string& text,
                std::initializer_list<EnumName<E>> names) const {
  std::string allowed;
  for (const auto& n : names) {
    if (text == n.name) return n.value;
    allowed += allowed.empty() ? "" : ", ";
    allowed += n.name;
  }
  fail(key, "'" + text + "' is not one of: " + allowed);
}

template <typename T>
std::vector<T> Node::get_list(std::string_view key, std::size_t min_len,
                              std::size_t max_len) const {
  const YAML::Node seq = require(key);
  if (!seq.IsSequence()) fail(key, "expected a list");
  if (seq.size() < min_len || seq.size() > max_len) {
    fail(key, "list has " + std::to_string(seq.size()) + " entries, expected " +
                  (min_len == max_len ? std::to_string(min_len)
                                      : std::to_string(min_len) + " to " +
                                            (max_len == std::numeric_limits<std::size_t>::max()
                                                 ? std::string("any number")
                                                 : std::to_string(max_len))));
  }
  std::vector<T> out;
  out.reserve(seq.size());
  for (std::size_t i = 0; i < seq.size(); ++i) {
    const std::string item_key = std::string(key) + "[" + std::to_string(i) + "]";
    out.push_back(convert<T>(item_key, seq[i]));
  }
  return out;
}

}  // namespace exo::config
