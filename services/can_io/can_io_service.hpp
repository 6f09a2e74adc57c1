#pragma once
/// exo_can_io: the CANopen master and the last safety authority before the drives.
/// A thin adapter: io::CanMaster (SYNC, PDOs, NMT, heartbeats, CiA 402) and io::SafetyGate
/// (clamp, soft limits, watchdog, safe state) do the work; this class wires them to DDS:
/// SensorFrame out every SYNC, JointCommand in.
///
/// Bad JointCommands: one whose seq repeats or goes back (`old_commands`) or names a frame not
/// yet sent (`future_commands`) is refused and the newest good command stays; refused ones are
/// counted in the reader's rejected samples too, and logged rate-limited. A non-finite torque
/// is taken and puts the gate into its safe state (`invalid_commands`), a torque above the
/// limit is clamped (`torque_clamped`).

#include <memory>
#include <string>
#include <vector>

#include "can/frame_map.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "io/bus_set.hpp"
#include "io/can_master.hpp"
#include "io/safety_gate.hpp"
#include "rt/latency_histogram.hpp"
#include "service/service.hpp"

namespace exo::can_io {

/// State of exo_can_io, reported in ServiceStatus (mapped onto exo::ServiceState).
enum class IoState : std::uint8_t {
  kInit,            ///< before the first SYNC                          -> STATE_INIT
  kPreOperational,  ///< nodes started, drives not yet operation enabled -> STATE_CONFIGURED
  kOperational,     ///< drives enabled, commands passing               -> STATE_ACTIVE
  kSafe,            ///< safe state commanded (stale/invalid commands)  -> STATE_SAFE
  kFault,           ///< a node missing, EMCY, or a drive in fault      -> STATE_FAULT
};
const char* to_string(IoState s);

struct CanIoConfig {
  std::string frame_map_path;
  can::FrameMap frame_map;
  io::BusSetConfig buses;
  io::MasterConfig master;
  io::SafetyConfig safety;
  std::int64_t tpdo_window_us = 600;   ///< after SYNC, wait this long for the TPDOs
  bool fault_reset_on_request = true;  ///< SIGUSR2 resets drive faults (and re-arms)

  static CanIoConfig from_config(const config::Node& root);
};

class CanIoService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  void configure(service::Context& ctx) override;
  service::LoopSpec loop_spec() const override;
  void activate() override;
  std::int64_t update(std::int64_t now_ns) noexcept override;
  void report() override;
  void shutdown() noexcept override;

 private:
  void publish_counters() noexcept;
  void set_state(IoState s, std::int64_t now_ns) noexcept;

  CanIoConfig config_;
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;
  logging::RtLog* rt_log_ = nullptr;
  const std::atomic<std::uint64_t>* operator_requests_ = nullptr;
  std::uint64_t operator_requests_seen_ = 0;

  std::vector<std::unique_ptr<can::CanBus>> buses_;
  std::unique_ptr<io::CanMaster> master_;
  std::unique_ptr<io::SafetyGate> gate_;
  std::unique_ptr<dds::RtWriter<exo::SensorFramePubSubType>> frame_writer_;
  std::unique_ptr<dds::RtReader<exo::JointCommandPubSubType>> command_reader_;

  exo::SensorFrame frame_;
  exo::JointCommand command_;
  // End-to-end latency of the loop: SensorFrame source stamp (the SYNC) to the arrival of the
  // JointCommand of that seq in this process. Real-time thread only; logged at shutdown.
  std::unique_ptr<rt::LatencyHistogram> command_latency_;
  io::GateCommand newest_;
  bool have_command_ = false;
  std::uint64_t old_commands_ = 0;
  std::uint64_t future_commands_ = 0;
  bool started_ = false;
  IoState state_ = IoState::kInit;
  JointVector last_torque_ = JointVector::Zero();

  struct Counters {
    std::atomic<std::uint64_t>* frames_in = nullptr;
    std::atomic<std::uint64_t>* frames_out = nullptr;
    std::atomic<std::uint64_t>* decode_errors = nullptr;
    std::atomic<std::uint64_t>* incomplete_cycles = nullptr;
    std::atomic<std::uint64_t>* stale_commands = nullptr;
    std::atomic<std::uint64_t>* late_commands = nullptr;
    std::atomic<std::uint64_t>* invalid_commands = nullptr;
    std::atomic<std::uint64_t>* torque_clamped = nullptr;
    std::atomic<std::uint64_t>* limit_blocked = nullptr;
    std::atomic<std::uint64_t>* safe_entries = nullptr;
    std::atomic<std::uint64_t>* rearms = nullptr;
    std::atomic<std::uint64_t>* bus_errors = nullptr;
    std::atomic<std::uint64_t>* emcy = nullptr;
    std::atomic<std::uint64_t>* nodes_missing = nullptr;
    std::atomic<std::uint64_t>* send_failures = nullptr;
    std::atomic<std::uint64_t>* newest_command_seq = nullptr;
    std::atomic<std::uint64_t>* old_commands = nullptr;     ///< seq repeated or going back
    std::atomic<std::uint64_t>* future_commands = nullptr;  ///< seq of a frame not yet sent
  } counters_;
};

}  // namespace exo::can_io
