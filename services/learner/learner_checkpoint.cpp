#include "learner_checkpoint.hpp"

#include <cerrno>
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>
#include <vector>

namespace exo::learner {

namespace {

constexpr std::string_view kMagic = "exo-learner-checkpoint";

struct Failure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

std::string hex64(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
  return buf;
}

void put_double(std::string& out, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);  // exact round trip
  out += buf;
}

learning::CheckpointError error(learning::CheckpointError::Kind kind, const std::string& name,
                                const std::string& what) {
  return learning::CheckpointError{kind, "checkpoint " + name + ": " + what};
}

std::vector<std::uint64_t> counter_values(const PlannerCounters& c) {
  return {c.records, c.accepted,   c.mean_cycles, c.unknown_policy,     c.rollout_mismatch,
          c.stale,   c.bad_cycles, c.lost,        c.policies_published, c.policies_refused};
}

// Reads lines and tokens from the body; throws Failure naming the line.
class Cursor {
 public:
  explicit Cursor(std::string_view text) : text_(text) {}
  std::vector<std::string> line(std::string_view label) {
    if (pos_ >= text_.size()) fail("ends before '" + std::string(label) + "'");
    const std::size_t eol = text_.find('\n', pos_);
    if (eol == std::string_view::npos) fail("line without end");
    std::istringstream in(std::string(text_.substr(pos_, eol - pos_)));
    pos_ = eol + 1;
    ++line_no_;
    std::vector<std::string> tokens;
    for (std::string t; in >> t;) tokens.push_back(t);
    if (tokens.empty() || tokens[0] != label) {
      fail("expected '" + std::string(label) + "', found '" +
           (tokens.empty() ? std::string() : tokens[0]) + "'");
    }
    return tokens;
  }
  std::string bytes(std::size_t n) {
    if (pos_ + n > text_.size()) fail("embedded learning state is cut short");
    std::string s(text_.substr(pos_, n));
    pos_ += n;
    for (char c : s) line_no_ += c == '\n' ? 1 : 0;
    return s;
  }
  bool at_end() const { return pos_ >= text_.size(); }
  [[noreturn]] void fail(const std::string& what) const {
    throw Failure("line " + std::to_string(line_no_ + 1) + ": " + what);
  }
  std::uint64_t u64(const std::string& t) const {
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(t.c_str(), &end, 10);
    if (t.empty() || *end != '\0' || errno != 0 || t.front() == '-') {
      fail("'" + t + "' is not an unsigned integer");
    }
    return v;
  }
  double f64(const std::string& t) const {
    char* end = nullptr;
    const double v = std::strtod(t.c_str(), &end);
    if (t.empty() || *end != '\0') fail("'" + t + "' is not a number");
    return v;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 1;
};

}  // namespace

std::string serialize_learner_checkpoint(const LearnerCheckpoint& c) {
  std::string out = std::string(kMagic) + " " + std::to_string(kLearnerCheckpointVersion) + "\n";
  out += "next_policy_id " + std::to_string(c.planner.next_policy_id) + "\n";
  out += "next_rollout_id " + std::to_string(c.planner.next_rollout_id) + "\n";
  out += "model_id " + std::to_string(c.model_id) + "\n";
  out += "counters";
  for (std::uint64_t v : counter_values(c.planner.counters)) out += " " + std::to_string(v);
  out += "\n";
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if (!c.planner.legs[leg]) {
      out += "leg " + std::to_string(leg) + " none\n";
      continue;
    }
    const std::string inner = learning::serialize_checkpoint(*c.planner.legs[leg]);
    out += "leg " + std::to_string(leg) + " " + std::to_string(inner.size()) + "\n";
    out += inner;
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    out += "window " + std::to_string(j) + " " + std::to_string(c.window[j].size()) + " " +
           std::to_string(c.window_dim) + "\n";
    for (const IntentPair& p : c.window[j]) {
      out += "pair";
      for (std::size_t d = 0; d < c.window_dim; ++d) {
        out += ' ';
        put_double(out, p.x[d]);
      }
      out += ' ';
      put_double(out, p.y);
      out += '\n';
    }
  }
  out += "checksum " + hex64(learning::fnv1a64(out)) + "\n";
  return out;
}

learning::Expected<LearnerCheckpoint, learning::CheckpointError> parse_learner_checkpoint(
    const std::string& text, const std::string& name) {
  using Kind = learning::CheckpointError::Kind;
  using learning::unexpected;
  if (text.compare(0, kMagic.size(), kMagic) != 0) {
    return unexpected(error(Kind::kNotCheckpoint, name, "not an exo_learner checkpoint"));
  }
  const std::size_t tail = text.rfind("\nchecksum ");
  if (tail == std::string::npos) {
    return unexpected(error(Kind::kChecksum, name, "checksum line missing (file truncated?)"));
  }
  const std::string body = text.substr(0, tail + 1);
  std::string stored = text.substr(tail + 10);
  while (!stored.empty() && (stored.back() == '\n' || stored.back() == '\r')) stored.pop_back();
  if (stored != hex64(learning::fnv1a64(body))) {
    return unexpected(error(Kind::kChecksum, name, "checksum mismatch (file corrupt or altered)"));
  }
  const std::size_t eol = body.find('\n');
  const std::string version = body.substr(kMagic.size() + 1, eol - kMagic.size() - 1);
  if (version != std::to_string(kLearnerCheckpointVersion)) {
    return unexpected(error(Kind::kVersion, name,
                            "format version " + version + ", this build reads version " +
                                std::to_string(kLearnerCheckpointVersion)));
  }
  try {
    Cursor cur(std::string_view(body).substr(eol + 1));
    LearnerCheckpoint c;
    auto one = [&](std::string_view label) {
      const std::vector<std::string> t = cur.line(label);
      if (t.size() != 2) cur.fail("'" + std::string(label) + "' needs one value");
      return cur.u64(t[1]);
    };
    c.planner.next_policy_id = static_cast<std::uint32_t>(one("next_policy_id"));
    c.planner.next_rollout_id = static_cast<std::uint32_t>(one("next_rollout_id"));
    c.model_id = static_cast<std::uint32_t>(one("model_id"));
    const std::vector<std::string> counters = cur.line("counters");
    if (counters.size() != 11) cur.fail("counters needs 10 values");
    PlannerCounters& k = c.planner.counters;
    std::uint64_t* fields[] = {
        &k.records, &k.accepted,   &k.mean_cycles, &k.unknown_policy,     &k.rollout_mismatch,
        &k.stale,   &k.bad_cycles, &k.lost,        &k.policies_published, &k.policies_refused};
    for (std::size_t i = 0; i < 10; ++i) *fields[i] = cur.u64(counters[i + 1]);
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      const std::vector<std::string> t = cur.line("leg");
      if (t.size() != 3 || cur.u64(t[1]) != leg)
        cur.fail("expected 'leg " + std::to_string(leg) + " ...'");
      if (t[2] == "none") continue;
      const std::string inner = cur.bytes(static_cast<std::size_t>(cur.u64(t[2])));
      auto state =
          learning::parse_checkpoint(inner, name + " (" + std::string(kLegNames[leg]) + " leg)");
      if (!state) return unexpected(state.error());
      c.planner.legs[leg] = std::move(state.value());
    }
    for (std::size_t j = 0; j < kJoints; ++j) {
      const std::vector<std::string> t = cur.line("window");
      if (t.size() != 4 || cur.u64(t[1]) != j)
        cur.fail("expected 'window " + std::to_string(j) + " ...'");
      const std::uint64_t pairs = cur.u64(t[2]);
      const std::uint64_t dim = cur.u64(t[3]);
      if (dim < 1 || dim > spgp::kMaxInputs) cur.fail("window dimension out of range");
      if (pairs > 10000000) cur.fail("implausible window size");
      c.window_dim = static_cast<std::size_t>(dim);
      for (std::uint64_t i = 0; i < pairs; ++i) {
        const std::vector<std::string> v = cur.line("pair");
        if (v.size() != dim + 2) cur.fail("pair needs " + std::to_string(dim + 1) + " values");
        IntentPair p;
        for (std::size_t d = 0; d < dim; ++d) p.x[d] = cur.f64(v[d + 1]);
        p.y = cur.f64(v[dim + 1]);
        c.window[j].push_back(p);
      }
    }
    if (!cur.at_end()) cur.fail("unexpected content after the last field");
    return c;
  } catch (const Failure& e) {
    return unexpected(error(Kind::kFormat, name, e.what()));
  }
}

std::optional<learning::CheckpointError> save_learner_checkpoint(const std::string& path,
                                                                 const LearnerCheckpoint& c) {
  return learning::write_file_atomic(path, serialize_learner_checkpoint(c));
}

learning::Expected<LearnerCheckpoint, learning::CheckpointError> load_learner_checkpoint(
    const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return learning::unexpected(error(learning::CheckpointError::Kind::kIo, path,
                                      std::string("cannot read: ") + std::strerror(errno)));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) {
    return learning::unexpected(error(learning::CheckpointError::Kind::kIo, path, "read error"));
  }
  return parse_learner_checkpoint(buffer.str(), path);
}

}  // namespace exo::learner
