#pragma once
/// The CANopen master of exo_can_io, one SYNC cycle at a time, without DDS.
///
/// Cycle n (real-time thread, at the period):
///   1. send_commands_and_sync(torque): the RPDOs due in cycle n carry the torque the safety
///      gate passed and the CiA 402 controlwords, then SYNC n goes out on every bus. The drives
///      apply the RPDOs at SYNC n (CiA 402 cyclic synchronous torque).
///   2. collect(deadline): TPDOs, heartbeats and EMCYs are received and decoded until every
///      TPDO due in cycle n arrived or the deadline passed; the process image then holds
///      SYNC n's feedback with `feedback_mask` saying what arrived.
/// Velocity is estimated from position where the frame map carries none: a first-order
/// low-pass of the position difference over the measured SYNC interval.
///
/// Network management: start() sends NMT start to all nodes; heartbeats are consumed (a node
/// whose heartbeat is older than `heartbeat_timeout_factor` x its period is missing: a fault);
/// EMCY with a non-zero error code is a fault of that node; each drive's CiA 402 state machine
/// is walked to operation enabled (Cia402Master), and a fault is reset only on request.
/// Real-time safe after construction: no allocation, no exceptions, no lock.

#include <array>
#include <cstdint>
#include <vector>

#include "can/can_bus.hpp"
#include "can/canopen.hpp"
#include "can/cia402.hpp"
#include "can/frame_map.hpp"
#include "config/config.hpp"
#include "core/joints.hpp"

namespace exo::io {

struct MasterConfig {
  double heartbeat_timeout_factor = 2.5;  ///< missing when older than factor x period
  std::int64_t startup_grace_ms = 3000;   ///< nodes may be silent this long after start()
  double velocity_cutoff_hz = 40.0;       ///< low-pass of the position-difference velocity
  bool sync_counter = false;              ///< SYNC with the CiA 301 counter byte

  /// Keys: heartbeat_timeout_factor, startup_grace_ms, velocity_cutoff_hz, sync_counter.
  static MasterConfig from_config(const config::Node& node);
};

/// Health of one CANopen node.
struct NodeHealth {
  std::uint8_t node = 0;
  std::uint8_t bus = 0;
  std::uint16_t heartbeat_period_ms = 0;  ///< 0: not monitored
  bool seen = false;                      ///< a heartbeat arrived since start()
  bool missing = false;                   ///< heartbeat overdue (after the grace time)
  can::NmtState nmt = can::NmtState::kBootUp;
  std::int64_t last_heartbeat_ns = 0;
  std::uint16_t emcy_code = 0;  ///< last EMCY error code (0: none or reset)
  std::uint64_t emcy_count = 0;
};

struct MasterCounters {
  std::uint64_t cycles = 0;
  std::uint64_t frames_in = 0;
  std::uint64_t frames_out = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t decode_errors = 0;      ///< frames the map rejected
  std::uint64_t incomplete_cycles = 0;  ///< cycles whose TPDOs did not all arrive in time
  std::uint64_t emcy = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t saturated = 0;  ///< command values clamped to their wire type
};

class CanMaster {
 public:
  /// `buses[i]` is the open bus of map.buses()[i]. Not real-time safe.
  CanMaster(const can::FrameMap& map, const MasterConfig& config, std::vector<can::CanBus*> buses);

  /// NMT start of every node and the start of the heartbeat grace time. Real-time safe.
  void start(std::int64_t now_ns) noexcept;

  /// Step 1 of a cycle (see file comment). Returns the cycle number (seq) of this SYNC.
  std::uint64_t send_commands_and_sync(const JointVector& torque_nm, std::int64_t now_ns) noexcept;
  /// Step 2: receives until all TPDOs due arrived or `deadline_ns` (CLOCK_MONOTONIC) passed.
  /// Returns true when all arrived.
  bool collect(std::int64_t deadline_ns) noexcept;

  /// Feedback and command of the current cycle.
  const can::ProcessImage& image() const noexcept { return image_; }
  /// Estimated (or measured) joint velocity [rad/s].
  const JointVector& velocity() const noexcept { return velocity_; }
  JointVector position() const noexcept;
  std::uint64_t seq() const noexcept { return seq_; }
  std::int64_t sync_stamp_ns() const noexcept { return sync_ns_; }

  /// Drives: CiA 402 state decoded from the last statusword, and the goal.
  can::Cia402State drive_state(std::size_t joint) const noexcept { return cia402_[joint].state(); }
  void set_drive_goal(can::Cia402Goal goal) noexcept;
  /// Asks every drive in fault for one fault reset; clears EMCY faults. Real-time safe.
  void request_fault_reset() noexcept;

  /// True when every drive reports operation enabled.
  bool drives_enabled() const noexcept;
  /// A node is missing, reported an EMCY fault, or a drive is in fault: the machine must be
  /// held safe. Real-time safe.
  bool faulted() const noexcept;
  const std::vector<NodeHealth>& nodes() const noexcept { return nodes_; }
  const MasterCounters& counters() const noexcept { return counters_; }
  const can::CodecCounters& codec_counters() const noexcept { return map_.counters(); }
  const can::FrameMap& map() const noexcept { return map_; }

 private:
  void handle(std::size_t bus, const can::CanFrame& frame, std::int64_t now_ns) noexcept;
  void update_health(std::int64_t now_ns) noexcept;
  void update_velocity(std::int64_t now_ns) noexcept;
  NodeHealth* node(std::size_t bus, std::uint8_t id) noexcept;
  void send(std::size_t bus, const can::CanFrame& frame) noexcept;

  can::FrameMap map_;
  MasterConfig config_;
  std::vector<can::CanBus*> buses_;
  std::vector<NodeHealth> nodes_;
  std::array<can::Cia402Master, kJoints> cia402_{};
  std::array<bool, kJoints> has_drive_{};
  std::array<double, kJoints> torque_lsb_nm_{};  // wire resolution of the target torque
  bool map_has_velocity_ = false;
  can::ProcessImage image_;
  JointVector velocity_ = JointVector::Zero();
  JointVector last_position_ = JointVector::Zero();
  bool have_last_position_ = false;
  std::int64_t last_position_ns_ = 0;
  std::uint64_t seq_ = 0;
  std::int64_t sync_ns_ = 0;
  std::int64_t start_ns_ = 0;
  bool started_ = false;
  std::uint64_t expected_mask_ = 0;  // bit per TPDO index (tpdo_index_) due this cycle
  std::uint64_t arrived_mask_ = 0;
  std::vector<std::uint16_t> tpdo_pdos_;      // pdo index of each TPDO, position = bit
  std::vector<std::uint64_t> tpdo_bus_mask_;  // per bus: the bits of its TPDOs
  MasterCounters counters_;
};

}  // namespace exo::io
