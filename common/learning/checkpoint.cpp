#include "learning/checkpoint.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

namespace exo::learning {

namespace {

constexpr std::string_view kMagic = "exo-learning-checkpoint";

// ---- writing ----

class Writer {
 public:
  void u64(std::string_view label, std::uint64_t v) {
    begin(label);
    out_ += std::to_string(v);
    out_ += '\n';
  }
  void f64(std::string_view label, double v) {
    begin(label);
    put(v);
    out_ += '\n';
  }
  void vec(std::string_view label, const Eigen::VectorXd& v) {
    begin(label);
    out_ += std::to_string(v.size());
    for (Eigen::Index i = 0; i < v.size(); ++i) {
      out_ += ' ';
      put(v[i]);
    }
    out_ += '\n';
  }
  void mat(std::string_view label, const Eigen::MatrixXd& m) {
    begin(label);
    out_ += std::to_string(m.rows()) + " " + std::to_string(m.cols());
    for (Eigen::Index c = 0; c < m.cols(); ++c) {
      for (Eigen::Index r = 0; r < m.rows(); ++r) {
        out_ += ' ';
        put(m(r, c));
      }
    }
    out_ += '\n';
  }
  std::string take() { return std::move(out_); }

 private:
  void begin(std::string_view label) {
    out_ += label;
    out_ += ' ';
  }
  void put(double v) {
    char buf[64];
    // %a is exact: parsing it back with strtod gives the same bits (NaN and inf included).
    std::snprintf(buf, sizeof buf, "%a", v);
    out_ += buf;
  }
  std::string out_;
};

void write_rollout(Writer& w, const Rollout& r) {
  w.vec("theta", r.theta);
  w.vec("step_costs", r.cost.step_costs);
  w.f64("terminal_cost", r.cost.terminal_cost);
  w.f64("control_cost", r.cost.control_cost);
  w.f64("total_cost", r.cost.total_cost);
}

void write_learner(Writer& w, const LearnerState& s) {
  w.u64("algorithm", static_cast<std::uint64_t>(s.algorithm));
  const Distribution& d = s.search.distribution;
  w.vec("mean", d.mean);
  w.f64("sigma", d.sigma);
  w.mat("A", d.A);
  w.mat("A_inv", d.A_inv);
  const AdaptationState& a = s.search.adaptation;
  w.f64("p_succ", a.p_succ);
  w.vec("p_c", a.p_c);
  w.vec("p_sigma", a.p_sigma);
  w.mat("C", a.C);
  w.vec("scale", a.scale);
  w.f64("last_mean_cost", a.last_mean_cost);
  w.u64("updates", a.updates);
  for (std::size_t i = 0; i < 4; ++i) w.u64("rng_word", s.rng.words[i]);
  w.u64("rng_has_spare", s.rng.has_spare ? 1 : 0);
  w.f64("rng_spare", s.rng.spare);
  w.u64("next_id", s.next_id);
  w.u64("fresh", s.fresh.size());
  for (const Rollout& r : s.fresh) write_rollout(w, r);
  w.f64("mean_cost", s.mean_cost);
  w.u64("reused", s.reused.size());
  for (const Rollout& r : s.reused) write_rollout(w, r);
  w.vec("best_theta", s.best_theta);
  w.f64("best_cost", s.best_cost);
  w.u64("clipped_samples", s.bounds.clipped_samples);
  w.u64("resampled", s.bounds.resampled);
  w.u64("clipped_means", s.bounds.clipped_means);
  w.u64("discarded", s.discarded);
}

// ---- reading ----

struct ParseFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Reader {
 public:
  explicit Reader(std::string_view text) : text_(text) {}

  std::uint64_t u64(std::string_view label) {
    next_line(label);
    const std::uint64_t v = parse_u64(token());
    end_line();
    return v;
  }
  double f64(std::string_view label) {
    next_line(label);
    const double v = parse_f64(token());
    end_line();
    return v;
  }
  Eigen::VectorXd vec(std::string_view label) {
    next_line(label);
    const std::uint64_t n = parse_size(token());
    Eigen::VectorXd v(static_cast<Eigen::Index>(n));
    for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = parse_f64(token());
    end_line();
    return v;
  }
  Eigen::MatrixXd mat(std::string_view label) {
    next_line(label);
    const std::uint64_t r = parse_size(token());
    const std::uint64_t c = parse_size(token());
    Eigen::MatrixXd m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c));
    for (Eigen::Index j = 0; j < m.cols(); ++j) {
      for (Eigen::Index i = 0; i < m.rows(); ++i) m(i, j) = parse_f64(token());
    }
    end_line();
    return m;
  }
  bool at_end() const { return pos_ >= text_.size(); }
  std::size_t line() const { return line_no_; }

 private:
  void next_line(std::string_view label) {
    if (pos_ >= text_.size()) fail("ends before '" + std::string(label) + "'");
    const std::size_t eol = text_.find('\n', pos_);
    line_ = text_.substr(pos_, eol == std::string_view::npos ? std::string_view::npos : eol - pos_);
    pos_ = eol == std::string_view::npos ? text_.size() : eol + 1;
    ++line_no_;
    cursor_ = 0;
    const std::string_view got = token();
    if (got != label) {
      fail("expected '" + std::string(label) + "', found '" + std::string(got) + "'");
    }
  }
  std::string_view token() {
    while (cursor_ < line_.size() && line_[cursor_] == ' ') ++cursor_;
    const std::size_t start = cursor_;
    while (cursor_ < line_.size() && line_[cursor_] != ' ') ++cursor_;
    return line_.substr(start, cursor_ - start);
  }
  void end_line() {
    while (cursor_ < line_.size() && line_[cursor_] == ' ') ++cursor_;
    if (cursor_ != line_.size()) fail("unexpected extra values");
  }
  std::uint64_t parse_u64(std::string_view t) {
    const std::string s(t);
    char* end = nullptr;
    errno = 0;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (s.empty() || end != s.c_str() + s.size() || errno != 0 || s.front() == '-') {
      fail("'" + s + "' is not an unsigned integer");
    }
    return v;
  }
  std::uint64_t parse_size(std::string_view t) {
    const std::string s(t);
    char* end = nullptr;
    const unsigned long long v = std::strtoull(s.c_str(), &end, 10);
    if (s.empty() || end != s.c_str() + s.size() || v > (1ULL << 24)) {
      fail("'" + s + "' is not a valid size");
    }
    return v;
  }
  double parse_f64(std::string_view t) {
    const std::string s(t);
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size()) fail("'" + s + "' is not a number");
    return v;
  }
  [[noreturn]] void fail(const std::string& what) const {
    throw ParseFailure("line " + std::to_string(line_no_ + 1) + ": " + what);
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  std::size_t line_no_ = 1;  // the header line is consumed before the Reader starts
  std::string_view line_;
  std::size_t cursor_ = 0;
};

Rollout read_rollout(Reader& r) {
  Rollout out;
  out.theta = r.vec("theta");
  out.cost.step_costs = r.vec("step_costs");
  out.cost.terminal_cost = r.f64("terminal_cost");
  out.cost.control_cost = r.f64("control_cost");
  out.cost.total_cost = r.f64("total_cost");
  return out;
}

LearnerState read_learner(Reader& r) {
  LearnerState s;
  const std::uint64_t alg = r.u64("algorithm");
  if (alg > static_cast<std::uint64_t>(Algorithm::kCmaes)) {
    throw ParseFailure("unknown algorithm " + std::to_string(alg));
  }
  s.algorithm = static_cast<Algorithm>(alg);
  Distribution& d = s.search.distribution;
  d.mean = r.vec("mean");
  d.sigma = r.f64("sigma");
  d.A = r.mat("A");
  d.A_inv = r.mat("A_inv");
  AdaptationState& a = s.search.adaptation;
  a.p_succ = r.f64("p_succ");
  a.p_c = r.vec("p_c");
  a.p_sigma = r.vec("p_sigma");
  a.C = r.mat("C");
  a.scale = r.vec("scale");
  a.last_mean_cost = r.f64("last_mean_cost");
  a.updates = r.u64("updates");
  for (std::size_t i = 0; i < 4; ++i) s.rng.words[i] = r.u64("rng_word");
  s.rng.has_spare = r.u64("rng_has_spare") != 0;
  s.rng.spare = r.f64("rng_spare");
  s.next_id = r.u64("next_id");
  const std::uint64_t fresh = r.u64("fresh");
  if (fresh > 100000) throw ParseFailure("implausible batch size");
  for (std::uint64_t i = 0; i < fresh; ++i) s.fresh.push_back(read_rollout(r));
  s.mean_cost = r.f64("mean_cost");
  const std::uint64_t reused = r.u64("reused");
  if (reused > 100000) throw ParseFailure("implausible reuse count");
  for (std::uint64_t i = 0; i < reused; ++i) s.reused.push_back(read_rollout(r));
  s.best_theta = r.vec("best_theta");
  s.best_cost = r.f64("best_cost");
  s.bounds.clipped_samples = r.u64("clipped_samples");
  s.bounds.resampled = r.u64("resampled");
  s.bounds.clipped_means = r.u64("clipped_means");
  s.discarded = r.u64("discarded");
  return s;
}

std::string hex64(std::uint64_t v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%016" PRIx64, v);
  return buf;
}

CheckpointError error(CheckpointError::Kind kind, const std::string& name,
                      const std::string& what) {
  return CheckpointError{kind, "checkpoint " + name + ": " + what};
}

std::string errno_text(int e) { return std::strerror(e); }

// Writes all of `data` to fd, retrying on EINTR and short writes.
bool write_all(int fd, const std::string& data) {
  std::size_t done = 0;
  while (done < data.size()) {
    const ssize_t n = ::write(fd, data.data() + done, data.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

std::uint64_t fnv1a64(const std::string& text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

std::string serialize_checkpoint(const LearningState& state) {
  Writer w;
  w.u64("cycles", state.cycles);
  w.u64("goal_cycles_skipped", state.goal_cycles_skipped);
  w.u64("learners", state.goal ? 2 : 1);
  write_learner(w, state.shape_gain);
  if (state.goal) write_learner(w, *state.goal);
  std::string text = std::string(kMagic) + " " + std::to_string(kCheckpointVersion) + "\n";
  text += w.take();
  text += "checksum " + hex64(fnv1a64(text)) + "\n";
  return text;
}

Expected<LearningState, CheckpointError> parse_checkpoint(const std::string& text,
                                                          const std::string& name) {
  using Kind = CheckpointError::Kind;
  if (text.compare(0, kMagic.size(), kMagic) != 0) {
    return unexpected(error(Kind::kNotCheckpoint, name, "not a learning checkpoint (no header)"));
  }
  // The checksum line is the last line; everything before it is covered.
  const std::size_t tail = text.rfind("checksum ");
  if (tail == std::string::npos || (tail > 0 && text[tail - 1] != '\n')) {
    return unexpected(error(Kind::kChecksum, name, "checksum line missing (file truncated?)"));
  }
  std::string stored = text.substr(tail + 9);
  while (!stored.empty() && (stored.back() == '\n' || stored.back() == '\r')) stored.pop_back();
  const std::string body = text.substr(0, tail);
  if (stored != hex64(fnv1a64(body))) {
    return unexpected(error(Kind::kChecksum, name,
                            "checksum mismatch (file corrupt or altered): stored " + stored +
                                ", computed " + hex64(fnv1a64(body))));
  }
  const std::size_t eol = body.find('\n');
  const std::string header = body.substr(0, eol);
  const std::string version = header.substr(std::min(header.size(), kMagic.size() + 1));
  if (version != std::to_string(kCheckpointVersion)) {
    return unexpected(error(Kind::kVersion, name,
                            "format version " + version + ", this build reads version " +
                                std::to_string(kCheckpointVersion)));
  }
  try {
    Reader r(std::string_view(body).substr(eol + 1));
    LearningState s;
    s.cycles = r.u64("cycles");
    s.goal_cycles_skipped = r.u64("goal_cycles_skipped");
    const std::uint64_t learners = r.u64("learners");
    if (learners != 1 && learners != 2) throw ParseFailure("learners must be 1 or 2");
    s.shape_gain = read_learner(r);
    if (learners == 2) s.goal = read_learner(r);
    if (!r.at_end()) throw ParseFailure("unexpected content after the last field");
    return s;
  } catch (const ParseFailure& e) {
    return unexpected(error(Kind::kFormat, name, e.what()));
  }
}

std::optional<CheckpointError> save_checkpoint(const std::string& path,
                                               const LearningState& state) {
  return write_file_atomic(path, serialize_checkpoint(state));
}

std::optional<CheckpointError> write_file_atomic(const std::string& path, const std::string& text) {
  using Kind = CheckpointError::Kind;
  const std::string tmp = path + ".tmp";
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) return error(Kind::kIo, path, "cannot create " + tmp + ": " + errno_text(errno));
  if (!write_all(fd, text) || ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    return error(Kind::kIo, path, "cannot write " + tmp + ": " + errno_text(e));
  }
  if (::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return error(Kind::kIo, path, "cannot close " + tmp + ": " + errno_text(e));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return error(Kind::kIo, path, "cannot rename " + tmp + ": " + errno_text(e));
  }
  // The rename is durable only once the directory entry is on disk.
  const std::size_t slash = path.rfind('/');
  const std::string dir =
      slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
  const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd < 0)
    return error(Kind::kIo, path, "cannot open directory " + dir + ": " + errno_text(errno));
  const int rc = ::fsync(dfd);
  const int e = errno;
  ::close(dfd);
  if (rc != 0) return error(Kind::kIo, path, "cannot sync directory " + dir + ": " + errno_text(e));
  return std::nullopt;
}

Expected<LearningState, CheckpointError> load_checkpoint(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    return unexpected(error(CheckpointError::Kind::kIo, path, "cannot read: " + errno_text(errno)));
  }
  std::stringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) return unexpected(error(CheckpointError::Kind::kIo, path, "read error"));
  return parse_checkpoint(buffer.str(), path);
}

}  // namespace exo::learning
