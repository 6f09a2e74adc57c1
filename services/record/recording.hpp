#pragma once
/// The exo recording file (exo_record writes it, exo_replay reads it; docs/recording.md):
/// the topics first, then one record per sample as it arrived, each with its arrival time and
/// the sample's CDR bytes exactly as DDS delivered them. Version 1, little-endian integers.
/// Free of DDS: the bytes are opaque here. Not real-time safe (file I/O).
///
///   file    := magic "EXOREC\r\n" (8 bytes), u32 version (1), u32 topic count,
///              topic*, record*
///   topic   := u16 name length, name, u16 type length, type   (UTF-8, no terminator)
///   record  := u32 topic index, u32 payload length, i64 received_ns (CLOCK_MONOTONIC of the
///              recorder), i64 source_timestamp_ns (the writer's DDS source timestamp),
///              payload (the serialized sample, encapsulation header included)
///
/// A recorder that is killed leaves at most its last record cut short: the reader stops there
/// and says how many bytes it left.

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace exo::record {

inline constexpr char kMagic[8] = {'E', 'X', 'O', 'R', 'E', 'C', '\r', '\n'};
inline constexpr std::uint32_t kVersion = 1;
/// Larger payloads are refused as damage (an IntentModel is about 640 KiB).
inline constexpr std::uint32_t kMaxPayloadBytes = 16u << 20;

struct RecordedTopic {
  std::string name;  ///< e.g. exo/SensorFrame
  std::string type;  ///< e.g. exo::SensorFrame
};

struct Record {
  std::uint32_t topic = 0;  ///< index into the file's topics
  std::int64_t received_ns = 0;
  std::int64_t source_timestamp_ns = 0;
  std::vector<std::uint8_t> payload;
};

struct FileCloser {
  void operator()(std::FILE* f) const noexcept {
    if (f != nullptr) (void)std::fclose(f);
  }
};

class RecordingWriter {
 public:
  /// Creates `path` (replacing it) and writes the header. Throws std::runtime_error naming the
  /// path and the reason.
  static RecordingWriter create(const std::string& path, const std::vector<RecordedTopic>& topics);
  /// Appends one record; false when the file cannot be written (disk full ...).
  bool append(const Record& r) noexcept;
  /// Hands what is buffered to the kernel; false on failure.
  bool flush() noexcept;
  std::uint64_t records() const noexcept { return records_; }

 private:
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::uint64_t records_ = 0;
};

class RecordingReader {
 public:
  /// Opens and checks the header. Throws std::runtime_error naming the path and what is wrong
  /// (cannot open, not an exo recording, a version this build does not read, a damaged header).
  static RecordingReader open(const std::string& path);
  const std::vector<RecordedTopic>& topics() const noexcept { return topics_; }
  /// The next record; nullopt at the end of the file (as it was when opened) or at a damaged
  /// or cut record (damaged() then says what).
  std::optional<Record> next();
  /// "" when the file ended cleanly, else what was wrong and how many bytes were left.
  const std::string& damaged() const noexcept { return damaged_; }

 private:
  std::unique_ptr<std::FILE, FileCloser> file_;
  std::string path_;
  std::vector<RecordedTopic> topics_;
  std::string damaged_;
  std::uint64_t offset_ = 0;  // of the next record
  std::uint64_t size_ = 0;    // of the file when it was opened (a file still growing: later)
};

}  // namespace exo::record
