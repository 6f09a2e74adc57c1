#pragma once
/// A reader on one of the system's topics for exo_monitor: every sample is taken on Fast DDS's
/// listener thread the moment it arrives (so `hz` and `latency` see arrival times, not the
/// monitor's wake-ups) and queued with its arrival time, its source stamp and, for `echo`, its
/// text. The monitor is just another reader: the writers do not wait for it. Not real-time.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "dds/endpoints.hpp"
#include "dds/participant.hpp"
#include "dds/wakeup.hpp"

namespace exo::monitor {

enum class TapFormat { kNone, kJson, kText };

/// One sample as exo_monitor keeps it.
struct Arrival {
  std::int64_t received_ns = 0;       ///< CLOCK_MONOTONIC when it was taken here
  std::int64_t source_stamp_ns = -1;  ///< the sample's source_stamp_ns; -1: the type has none
  std::string text;                   ///< JSON or text lines (TapFormat); empty for kNone
};

class Tap {
 public:
  virtual ~Tap() = default;
  /// What arrived since the last call, oldest first.
  virtual std::vector<Arrival> drain() = 0;
  /// Samples not kept because nobody drained them (the queue holds kMaxQueued).
  virtual std::uint64_t dropped() const = 0;
  virtual const dds::ReaderCounters& counters() const = 0;
  static constexpr std::size_t kMaxQueued = 100'000;
};

/// The topics exo_monitor knows: name (exo/SensorFrame ...), IDL type and QoS class.
struct TopicInfo {
  const char* name;
  const char* type;
  dds::TopicClass cls;
  bool stamped;  ///< carries seq and source_stamp_ns (the real-time chain)
};
const std::vector<TopicInfo>& known_topics();
/// Finds a topic by its full name or by its short one ("SensorFrame"); null when unknown.
const TopicInfo* find_topic(const std::string& name);

/// A reader on `topic`, which must be known. `wakeup` (may be null) is signalled per sample.
std::unique_ptr<Tap> make_tap(const TopicInfo& topic, dds::Participant& participant,
                              TapFormat format, dds::Wakeup* wakeup);

}  // namespace exo::monitor
