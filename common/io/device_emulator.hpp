#pragma once
/// Every CAN node of the exoskeleton, played by exo_sim on top of the physics: the four drives
/// (CiA 402 device state machine, RPDO torque applied at SYNC, TPDO position/torque/statusword)
/// and the sensor nodes (cuff forces, foot switches, inclinometers), with NMT and heartbeats, on
/// the same frame map exo_can_io uses (role kDevices).
///
/// CANopen behaviour modelled:
///  - NMT: a node boots (heartbeat state boot-up), goes pre-operational, and sends PDOs only
///    once operational (NMT start). Stop / enter pre-operational / reset are honoured.
///  - SYNC: RPDO contents received before SYNC n are applied at SYNC n (torque to the
///    simulated drive, controlword to its CiA 402 state machine); then each node sends its
///    TPDOs due at its own SYNC count (transmission type N: every Nth SYNC since operational).
///  - Heartbeats at each node's configured period, with its NMT state.
/// Faults (inject_*): a node stops its heartbeat (and goes silent), a drive faults (EMCY +
/// CiA 402 fault), an EMCY without a fault, a sensor drops out (its TPDOs stop).
///  - RPDO deadline monitoring (CiA 301 RPDO event timer, 1400h sub 5), the drive's own last
///    line of defence when the master dies: a drive with torque enabled that receives no
///    target-torque RPDO for `rpdo_timeout` drops its torque to zero and disables (the abort
///    connection option "disable voltage", 6007h = 2: state switch-on disabled), and sends EMCY
///    8250h (RPDO timeout). The next RPDO that reaches it sends EMCY 0000h (error reset); the
///    master then walks it to operation enabled again as at start-up.
/// Real-time safe after construction.

#include <array>
#include <cstdint>
#include <vector>

#include "can/can_bus.hpp"
#include "can/canopen.hpp"
#include "can/cia402.hpp"
#include "can/frame_map.hpp"
#include "sim/simulator.hpp"

namespace exo::io {

struct EmulatorCounters {
  std::uint64_t frames_in = 0;
  std::uint64_t frames_out = 0;
  std::uint64_t send_failures = 0;
  std::uint64_t syncs = 0;           ///< on every bus
  std::uint64_t actuator_syncs = 0;  ///< on the bus(es) of the drives
  /// Counter byte of the last SYNC on a drives' bus (CiA 301, 1..240); 0: SYNC without one.
  /// Lines the drives' cycles up with the master's seq even if SYNCs were sent before the
  /// drives listened.
  std::uint8_t last_actuator_sync_counter = 0;
  /// actuator_syncs at the newest SYNC that gave a drive a non-zero torque (0: none yet): the
  /// SYNC the drives went to zero torque at is exact from it, however seldom it is sampled.
  std::uint64_t last_torque_sync = 0;
  std::uint64_t rpdos = 0;
  std::uint64_t decode_errors = 0;
  std::uint64_t nmt = 0;
  std::uint64_t rpdo_timeouts = 0;  ///< drives that dropped their torque for a missing RPDO
};

/// EMCY error codes the emulated drives send (CiA 301 table 21).
inline constexpr std::uint16_t kEmcyRpdoTimeout = 0x8250;
inline constexpr std::uint16_t kEmcyErrorReset = 0x0000;

class DeviceEmulator {
 public:
  /// `buses[i]` is the open bus of map.buses()[i]. Not real-time safe.
  DeviceEmulator(const can::FrameMap& map, std::vector<can::CanBus*> buses, sim::Simulator& sim);

  /// Boot: every node sends its boot-up heartbeat and enters pre-operational. Real-time safe.
  void boot(std::int64_t now_ns) noexcept;
  /// Handles one received frame (NMT, SYNC, RPDO). Real-time safe.
  void on_frame(std::size_t bus, const can::CanFrame& frame, std::int64_t now_ns) noexcept;
  /// Heartbeats and CiA 402 automatic transitions; call every loop pass. Real-time safe.
  void tick(std::int64_t now_ns) noexcept;

  /// Fault injection (real-time safe; `node` is a node id of the map).
  void inject_heartbeat_stop(std::uint8_t node) noexcept;
  void inject_drive_fault(std::size_t joint, std::uint16_t emcy_code) noexcept;
  void inject_emcy(std::uint8_t node, std::uint16_t code) noexcept;
  /// RPDO deadline of every drive (0: not monitored, the default). Not real-time safe.
  void set_rpdo_timeout(std::int64_t timeout_ns) noexcept { rpdo_timeout_ns_ = timeout_ns; }

  /// CiA 402 state of a drive, NMT state of a node.
  can::Cia402State drive_state(std::size_t joint) const noexcept { return drives_[joint].state(); }
  bool drive_torque_enabled(std::size_t joint) const noexcept {
    return drives_[joint].torque_enabled();
  }
  can::NmtState nmt_state(std::uint8_t node) const noexcept;
  const EmulatorCounters& counters() const noexcept { return counters_; }

 private:
  struct Node {
    std::uint8_t id = 0;
    std::uint8_t bus = 0;
    std::uint16_t heartbeat_period_ms = 0;
    can::NmtState nmt = can::NmtState::kBootUp;
    bool silent = false;  // heartbeat stopped: the node is gone
    std::int64_t next_heartbeat_ns = 0;
    std::uint64_t sync_count = 0;  // SYNCs since operational
    // The error it reported by EMCY and still has (0: none): cleared at boot and when its
    // drive is reset out of fault. Its RPDO-deadline recovery says 0000h only without one.
    std::uint16_t error_code = 0;
  };
  void send_emcy(const Node& n, std::uint16_t code) noexcept;
  Node* find(std::uint8_t id, std::size_t bus) noexcept;
  void send(std::size_t bus, const can::CanFrame& frame) noexcept;
  void on_sync(std::size_t bus, std::uint8_t counter) noexcept;
  void fill_feedback() noexcept;
  bool pdo_sender_active(std::size_t pdo) const noexcept;
  void check_rpdo_deadlines(std::int64_t now_ns) noexcept;

  can::FrameMap map_;
  std::vector<can::CanBus*> buses_;
  sim::Simulator& sim_;
  std::vector<Node> nodes_;
  std::vector<std::int16_t> pdo_node_;  // node index sending each TPDO (-1: none / shared)
  std::array<can::Cia402Device, kJoints> drives_{};
  std::array<int, kJoints> drive_node_{};  // index into nodes_
  std::array<bool, kJoints> has_drive_{};
  can::ProcessImage image_;     // feedback we send
  can::ProcessImage received_;  // commands received, applied at the next SYNC
  EmulatorCounters counters_;
  std::int64_t rpdo_timeout_ns_ = 0;
  std::array<std::int64_t, kJoints> last_rpdo_ns_{};    // 0: none since the drive was enabled
  std::array<bool, kJoints> rpdo_timed_out_{};          // waiting for an RPDO to send 0000h
  JointVector torque_at_drives_ = JointVector::Zero();  // what each drive applies now
};

}  // namespace exo::io
