#pragma once
/// exo_impedance: one JointCommand per SensorFrame, from the frame and the DesiredTrajectory of
/// the same seq, with the configured controller (variable impedance + computed torque, Eq. 5,
/// or SAC), the low-gain hold when DesiredTrajectory is late, and zero torque when SensorFrame
/// stops. The decisions are ImpedanceCore's (impedance_core.hpp, DDS-free, unit-tested); this
/// class wires it to DDS: two RtReaders, one RtWriter, and a timerfd that wakes the event loop
/// when a wait runs out (a frame's trajectory wait, the sensor timeout).

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "dds/rt_endpoints.hpp"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "impedance_core.hpp"
#include "service/service.hpp"

namespace exo::impedance {

class ImpedanceService final : public service::Service {
 public:
  ImpedanceService() = default;
  ~ImpedanceService() override;
  ImpedanceService(const ImpedanceService&) = delete;
  ImpedanceService& operator=(const ImpedanceService&) = delete;

  /// Reads `impedance:` and `control:`. Throws config::ConfigError.
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  /// Creates the controller, the readers, the writer and the timerfd. Throws on failure.
  void configure(service::Context& ctx) override;
  /// Event loop on the readers' wakeup and the timerfd.
  service::LoopSpec loop_spec() const override;
  /// Real-time: takes every queued SensorFrame and DesiredTrajectory, publishes the commands
  /// that are due, re-arms the timer. Returns the source stamp of the last command published.
  std::int64_t update(std::int64_t now_ns) noexcept override;
  /// Status thread: the status message (state, reason, DesiredTrajectory deadline misses).
  void report() override;
  void shutdown() noexcept override;

  /// For tests: the core (read only) and the configuration.
  const ImpedanceCore& core() const noexcept { return *core_; }
  const ImpedanceConfig& config() const noexcept { return config_; }

 private:
  void arm_timer(std::int64_t deadline_ns) noexcept;
  void publish_counters() noexcept;

  ImpedanceConfig config_;
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;
  logging::RtLog* rt_log_ = nullptr;

  std::unique_ptr<ImpedanceCore> core_;
  std::unique_ptr<dds::RtReader<exo::SensorFramePubSubType>> frame_reader_;
  std::unique_ptr<dds::RtReader<exo::DesiredTrajectoryPubSubType>> trajectory_reader_;
  std::unique_ptr<dds::RtWriter<exo::JointCommandPubSubType>> command_writer_;
  int timer_fd_ = -1;
  std::int64_t armed_ns_ = -1;  // the deadline the timer holds (-1: disarmed)

  // Real-time thread only.
  exo::SensorFrame frame_;
  exo::DesiredTrajectory trajectory_;
  exo::JointCommand command_;
  CoreState last_state_ = CoreState::kWaiting;

  // Written by the real-time thread, read by report().
  std::atomic<std::uint8_t> core_state_{0};
  std::atomic<std::uint64_t> newest_trajectory_seq_{0};
  std::atomic<std::uint64_t> last_command_seq_{0};

  struct Counters {
    std::atomic<std::uint64_t>* frames = nullptr;
    std::atomic<std::uint64_t>* trajectories = nullptr;
    std::atomic<std::uint64_t>* commands = nullptr;
    std::atomic<std::uint64_t>* matched = nullptr;
    std::atomic<std::uint64_t>* trajectory_late = nullptr;
    std::atomic<std::uint64_t>* trajectory_reused = nullptr;
    std::atomic<std::uint64_t>* hold_commands = nullptr;
    std::atomic<std::uint64_t>* hold_entries = nullptr;
    std::atomic<std::uint64_t>* frame_reused = nullptr;
    std::atomic<std::uint64_t>* frames_after_command = nullptr;
    std::atomic<std::uint64_t>* trajectories_after_command = nullptr;
    std::atomic<std::uint64_t>* trajectories_unused = nullptr;
    std::atomic<std::uint64_t>* sensor_timeouts = nullptr;
    std::atomic<std::uint64_t>* seq_restarts = nullptr;
    std::atomic<std::uint64_t>* command_queue_drops = nullptr;
    std::atomic<std::uint64_t>* saturated_cycles = nullptr;
    std::atomic<std::uint64_t>* rejected_measurements = nullptr;
    std::atomic<std::uint64_t>* rejected_references = nullptr;
    std::atomic<std::uint64_t>* clamped_gains = nullptr;
    std::atomic<std::uint64_t>* non_finite_outputs = nullptr;
    std::atomic<std::uint64_t>* mode_switches = nullptr;
    // Written by report() from the readers' DDS counters.
    std::atomic<std::uint64_t>* trajectory_deadline_misses = nullptr;
    std::atomic<std::uint64_t>* frame_deadline_misses = nullptr;
  } counters_;
};

}  // namespace exo::impedance
