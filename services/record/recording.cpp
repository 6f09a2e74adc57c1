#include "recording.hpp"

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace exo::record {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the recording's integers are written as in memory: little-endian hosts only");

template <typename T>
bool put(std::FILE* f, T v) {
  return std::fwrite(&v, sizeof v, 1, f) == 1;
}

template <typename T>
bool get(std::FILE* f, T& v) {
  return std::fread(&v, sizeof v, 1, f) == 1;
}

bool put_text(std::FILE* f, const std::string& s) {
  return put(f, static_cast<std::uint16_t>(s.size())) &&
         (s.empty() || std::fwrite(s.data(), 1, s.size(), f) == s.size());
}

bool get_text(std::FILE* f, std::string& s) {
  std::uint16_t n = 0;
  if (!get(f, n)) return false;
  s.resize(n);
  return n == 0 || std::fread(s.data(), 1, n, f) == n;
}

}  // namespace

RecordingWriter RecordingWriter::create(const std::string& path,
                                        const std::vector<RecordedTopic>& topics) {
  RecordingWriter w;
  w.file_.reset(std::fopen(path.c_str(), "wb"));
  if (!w.file_) {
    throw std::runtime_error("cannot create recording '" + path + "': " + std::strerror(errno));
  }
  std::FILE* f = w.file_.get();
  bool ok = std::fwrite(kMagic, 1, sizeof kMagic, f) == sizeof kMagic && put(f, kVersion) &&
            put(f, static_cast<std::uint32_t>(topics.size()));
  for (const RecordedTopic& t : topics) {
    if (t.name.size() > 0xFFFF || t.type.size() > 0xFFFF) ok = false;
    ok = ok && put_text(f, t.name) && put_text(f, t.type);
  }
  if (!ok || std::fflush(f) != 0) {
    throw std::runtime_error("cannot write recording '" + path + "': " + std::strerror(errno));
  }
  return w;
}

bool RecordingWriter::append(const Record& r) noexcept {
  std::FILE* f = file_.get();
  if (f == nullptr || r.payload.size() > kMaxPayloadBytes) return false;
  const bool ok = put(f, r.topic) && put(f, static_cast<std::uint32_t>(r.payload.size())) &&
                  put(f, r.received_ns) && put(f, r.source_timestamp_ns) &&
                  (r.payload.empty() ||
                   std::fwrite(r.payload.data(), 1, r.payload.size(), f) == r.payload.size());
  if (ok) ++records_;
  return ok;
}

bool RecordingWriter::flush() noexcept { return file_ && std::fflush(file_.get()) == 0; }

RecordingReader RecordingReader::open(const std::string& path) {
  RecordingReader r;
  r.path_ = path;
  r.file_.reset(std::fopen(path.c_str(), "rb"));
  if (!r.file_) {
    throw std::runtime_error("cannot open recording '" + path + "': " + std::strerror(errno));
  }
  std::FILE* f = r.file_.get();
  char magic[sizeof kMagic] = {};
  if (std::fread(magic, 1, sizeof magic, f) != sizeof magic ||
      std::memcmp(magic, kMagic, sizeof magic) != 0) {
    throw std::runtime_error("'" + path + "' is not an exo recording (no EXOREC header)");
  }
  std::uint32_t version = 0, count = 0;
  if (!get(f, version) || !get(f, count)) {
    throw std::runtime_error("recording '" + path + "': header cut short");
  }
  if (version != kVersion) {
    throw std::runtime_error("recording '" + path + "' is version " + std::to_string(version) +
                             "; this build reads version " + std::to_string(kVersion));
  }
  if (count > 1024) {
    throw std::runtime_error("recording '" + path + "': damaged header (" + std::to_string(count) +
                             " topics)");
  }
  r.topics_.resize(count);
  for (RecordedTopic& t : r.topics_) {
    if (!get_text(f, t.name) || !get_text(f, t.type)) {
      throw std::runtime_error("recording '" + path + "': header cut short");
    }
  }
  const long header = std::ftell(f);
  if (header < 0 || std::fseek(f, 0, SEEK_END) != 0) {
    throw std::runtime_error("recording '" + path + "': " + std::strerror(errno));
  }
  const long end = std::ftell(f);
  if (end < header || std::fseek(f, header, SEEK_SET) != 0) {
    throw std::runtime_error("recording '" + path + "': " + std::strerror(errno));
  }
  r.offset_ = static_cast<std::uint64_t>(header);
  r.size_ = static_cast<std::uint64_t>(end);
  return r;
}

std::optional<Record> RecordingReader::next() {
  std::FILE* f = file_.get();
  if (f == nullptr || !damaged_.empty() || offset_ == size_) return std::nullopt;
  constexpr std::uint64_t kHead = 4 + 4 + 8 + 8;
  const std::uint64_t left = size_ - offset_;
  auto cut = [&] {
    damaged_ = "the last record is cut short (" + std::to_string(left) + " bytes left unread)";
    return std::nullopt;
  };
  Record rec;
  std::uint32_t length = 0;
  if (left < kHead) return cut();
  if (!get(f, rec.topic) || !get(f, length) || !get(f, rec.received_ns) ||
      !get(f, rec.source_timestamp_ns)) {
    return cut();
  }
  if (rec.topic >= topics_.size() || length > kMaxPayloadBytes) {
    damaged_ = "a damaged record at byte " + std::to_string(offset_) + " (topic " +
               std::to_string(rec.topic) + ", " + std::to_string(length) + " bytes)";
    return std::nullopt;
  }
  if (left - kHead < length) return cut();
  rec.payload.resize(length);
  if (length != 0 && std::fread(rec.payload.data(), 1, length, f) != length) return cut();
  offset_ += kHead + length;
  return rec;
}

}  // namespace exo::record
