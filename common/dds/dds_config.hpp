#pragma once
/// DDS settings of one participant, from the `dds:` section of a service's YAML.
/// Not real-time safe (configure() only).

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"

namespace exo::dds {

/// Which transports the participant has.
enum class Transport {
  kSharedMemory,  ///< `shm`: same-host only; the real-time services
  kUdp,           ///< `udp`: UDPv4 only; a learner on another host
  kBoth,          ///< `both`: shared memory to local peers, UDP to remote ones
  kProfile,       ///< `profile`: as the XML profile says (Fast DDS defaults without a profile)
};

/// Data-sharing (zero-copy delivery between processes of one host, bypassing the transport).
enum class DataSharing { kOff, kOn };

/// QoS of one topic class.
struct TopicClassQos {
  std::int64_t deadline_ms = 0;          ///< 0: no deadline
  std::int64_t liveliness_lease_ms = 0;  ///< 0: infinite (no liveliness reports)
  std::int32_t history_depth = 1;        ///< keep-last depth
  DataSharing data_sharing = DataSharing::kOff;
};

struct QosConfig {
  /// Real-time topics: best effort, keep last 1, deadline, automatic liveliness.
  /// The deadline must exceed the period by at least 1 ms: Fast DDS 2.9 rounds the remaining
  /// time down to whole milliseconds after a miss (see docs/architecture.md).
  TopicClassQos realtime{3, 100, 1, DataSharing::kOff};
  /// State topics (Policy, IntentModel): reliable, transient local, keep last 1.
  TopicClassQos state{0, 0, 1, DataSharing::kOff};
  /// Record topics (CycleRecord): reliable, keep last N.
  TopicClassQos records{0, 0, 32, DataSharing::kOff};
  /// ServiceStatus: best effort, keep last 1, 1 Hz.
  TopicClassQos status{0, 3000, 1, DataSharing::kOff};
};

struct DdsConfig {
  int domain_id = 0;             ///< `domain_id` 0..232
  std::string participant_name;  ///< `participant_name` (default: the service name)
  Transport transport = Transport::kSharedMemory;  ///< `transport`: shm | udp | both | profile
  std::string profile_file;                 ///< `profile_file`: Fast DDS XML profiles to load
  std::string profile_name;                 ///< `profile_name`: participant profile in that file
  std::uint32_t shm_segment_kib = 2048;     ///< `shm_segment_kib`: shared-memory segment
  std::vector<std::string> udp_interfaces;  ///< `udp_interfaces`: whitelist (addresses)
  std::vector<std::string> initial_peers;   ///< `initial_peers`: unicast discovery peers
  std::string discovery_server;             ///< `discovery_server`: "ip:port" of a Fast DDS server
  double participant_lease_s = 5.0;  ///< `participant_lease_s`: a dead host is unmatched after
  /// `network_wait_s`: how long a participant meant for other hosts (network_wait.hpp) waits at
  /// creation for its interfaces to run before it gives up; 0 = do not wait.
  double network_wait_s = 30.0;
  QosConfig qos;  ///< `qos`: per topic class

  /// Reads the `dds:` node; `default_name` names the participant when the key is absent.
  static DdsConfig from_config(const config::Node& node, const std::string& default_name);
};

const char* to_string(Transport t);

}  // namespace exo::dds
