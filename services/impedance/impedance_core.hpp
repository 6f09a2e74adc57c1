#pragma once
/// The per-cycle logic of exo_impedance, free of DDS so that it is unit-tested in-process
/// (seq matching, late trajectory, hold, zero torque when SensorFrame stops, no allocation).
/// The service (impedance_service.hpp) feeds it the samples its RtReaders took and publishes
/// the commands step() returns; it owns one control::Controller.
///
/// One JointCommand per SensorFrame, keyed by the frame's `seq`:
///  - Frames and trajectories go into two small rings indexed by seq (kRingSize each).
///  - A frame is commanded as soon as the DesiredTrajectory of the same seq is there
///    ("matched"), with the configured controller (impedance, Eq. 5).
///  - A frame whose trajectory has not arrived `trajectory_wait_ns` after the frame did (its
///    arrival at this process), or whose trajectory can no longer come because a newer one
///    arrived, is commanded at once with the newest trajectory if that is at most
///    `max_trajectory_age_cycles` away from the frame ("trajectory_reused"), else in the
///    low-gain hold ("hold"). With no trajectory within that age at all (the stream stopped,
///    or none yet) nothing is waited for: the frame goes to the hold on arrival. So a command
///    leaves at most trajectory_wait_ns after its frame (at once in the hold), and exo_can_io
///    (which tolerates one late command, then goes safe) never starves while SensorFrame
///    flows, whatever exo_trajectory does. The first trajectory after a hold is taken for the
///    next frame.
///  - A DesiredTrajectory whose frame never arrived here (lost on this reader) is commanded
///    `frame_wait_ns` after it arrived with the latest earlier frame's measurement, when that
///    frame is at most `max_frame_age_cycles` older ("frame_reused"); seq and stamp are the
///    trajectory's (they name the frame it derives from).
///  - Commands leave in increasing seq: a frame or trajectory whose seq was already commanded
///    (or is older) never gives a second command (counted). A frame whose seq is more than
///    kSeqRestartGap (core/seq.hpp) below the newest seen means exo_can_io restarted its count: the
///    rings are cleared and the new sequence starts ("seq_restarts").
///  - No SensorFrame for `sensor_timeout_ns`: the controller is reset to zero torque with a zero
///    command ("sensor_timeouts"), and nothing is published (there is no cycle to answer, and
///    exo_can_io's own watchdog puts the drives into its safe state). When frames return, the
///    first command ramps in from zero at the controller's switch rate (bumpless), whatever
///    seq the new frames carry.
///  - SAC (controller: sac) uses no reference: every frame is commanded on arrival and
///    DesiredTrajectory is not waited for.
///
/// next_deadline_ns() says when step() must run again without a new sample (the service arms
/// a timerfd with it). Thread safety: none; the real-time thread owns it. Real-time: only the
/// constructor allocates or throws; every noexcept member is real-time safe.

#include <array>
#include <cstdint>
#include <span>

#include "config/config.hpp"
#include "control/control_config.hpp"
#include "control/controller.hpp"
#include "core/seq.hpp"

namespace exo::impedance {

/// Samples kept per ring (frames and trajectories each); a power of two.
inline constexpr std::size_t kRingSize = 16;

/// Settings of the `impedance:` section (timing) and the `control:` section (the controller).
struct ImpedanceConfig {
  /// Wait for a frame's DesiredTrajectory, from the frame's arrival [ns]
  /// (impedance.trajectory_wait_us).
  std::int64_t trajectory_wait_ns = 500'000;
  /// Newest trajectory usable for a frame whose own one is late, in cycles of seq.
  std::uint64_t max_trajectory_age_cycles = 3;
  /// Wait for the frame of a trajectory whose frame has not arrived [ns].
  std::int64_t frame_wait_ns = 100'000;
  /// Oldest frame usable for a trajectory whose own frame is missing, in cycles of seq.
  std::uint64_t max_frame_age_cycles = 2;
  /// No SensorFrame for this long -> zero torque [ns].
  std::int64_t sensor_timeout_ns = 10'000'000;
  /// The controller (controller: impedance | sac, gains, hold, limits, model).
  control::ControlConfig control;

  /// Reads `impedance:` and `control:` of the document root (both optional; every key has a
  /// default). Throws config::ConfigError naming the key. Not real-time safe.
  static ImpedanceConfig from_config(const config::Node& root);
};

/// One SensorFrame as the core needs it.
struct FrameSample {
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;    ///< source_stamp_ns of the frame (SYNC time) [ns]
  std::int64_t arrival_ns = 0;  ///< CLOCK_MONOTONIC when this process received it [ns]
  control::MeasuredState measured;
};

/// One DesiredTrajectory as the core needs it.
struct TrajectorySample {
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;    ///< source_stamp_ns of the frame it derives from [ns]
  std::int64_t arrival_ns = 0;  ///< CLOCK_MONOTONIC when this process received it [ns]
  control::ImpedanceReference reference;
};

/// What a command was computed from.
enum class Basis : std::uint8_t {
  kMatched,           ///< frame and trajectory of the same seq
  kTrajectoryReused,  ///< the frame's own trajectory late or lost: the newest one used
  kHold,              ///< no trajectory within max_trajectory_age_cycles: low-gain hold
  kFrameReused,       ///< the trajectory's frame missing: the latest earlier frame used
  kSac,               ///< SAC: the frame alone
};

/// One JointCommand to publish.
struct Command {
  std::uint64_t seq = 0;
  std::int64_t stamp_ns = 0;
  JointVector torque_nm = JointVector::Zero();
  control::ControlMode mode = control::ControlMode::kZeroTorque;  ///< active controller mode
  Basis basis = Basis::kMatched;
};

/// What the core does now (for ServiceStatus).
enum class CoreState : std::uint8_t {
  kWaiting,        ///< no SensorFrame yet
  kTracking,       ///< last command matched (or SAC)
  kBridging,       ///< last command reused a trajectory or a frame (within the age limits)
  kHold,           ///< last command was the hold: DesiredTrajectory late or missing
  kSensorTimeout,  ///< SensorFrame stopped: zero torque, nothing published
};
const char* to_string(CoreState s) noexcept;

/// Counters for ServiceStatus; they only grow (a restart of the sequence keeps them).
struct CoreCounters {
  std::uint64_t frames = 0;                ///< SensorFrames taken
  std::uint64_t trajectories = 0;          ///< DesiredTrajectories taken
  std::uint64_t commands = 0;              ///< JointCommands returned by step()
  std::uint64_t matched = 0;               ///< commands from the frame and trajectory of one seq
  std::uint64_t trajectory_late = 0;       ///< frames commanded without their own trajectory
  std::uint64_t trajectory_reused = 0;     ///< commands from another cycle's trajectory
  std::uint64_t hold = 0;                  ///< commands in the hold (no usable trajectory)
  std::uint64_t hold_entries = 0;          ///< changes into the hold
  std::uint64_t frame_reused = 0;          ///< commands from a trajectory whose frame was missing
  std::uint64_t frames_after_command = 0;  ///< frames whose seq was already commanded: dropped
  std::uint64_t trajectories_after_command = 0;  ///< trajectories after their cycle's command
  std::uint64_t trajectories_unused = 0;  ///< trajectories without a usable frame: no command
  std::uint64_t sensor_timeouts = 0;      ///< entries into zero torque (SensorFrame stopped)
  std::uint64_t seq_restarts = 0;         ///< the SensorFrame seq started again lower
};

class ImpedanceCore {
 public:
  /// Validates the controller config (std::invalid_argument) and sizes everything. Not
  /// real-time safe.
  explicit ImpedanceCore(const ImpedanceConfig& config);

  /// A SensorFrame taken from the reader. Real-time safe.
  void on_frame(const FrameSample& frame) noexcept;
  /// A DesiredTrajectory taken from the reader. Real-time safe.
  void on_trajectory(const TrajectorySample& trajectory) noexcept;
  /// Decides what is due at `now_ns` (CLOCK_MONOTONIC) and returns the commands to publish,
  /// in increasing seq (valid until the next call). Real-time safe.
  std::span<const Command> step(std::int64_t now_ns) noexcept;
  /// When step() must run next without a new sample (a wait or the sensor timeout runs out);
  /// -1: only a new sample can change anything. Real-time safe.
  std::int64_t next_deadline_ns() const noexcept;

  CoreState state() const noexcept { return state_; }
  const CoreCounters& counters() const noexcept { return counters_; }
  /// Controller counters summed over resets (a sensor timeout resets the controller).
  control::ControlCounters control_counters() const noexcept;
  const control::Controller& controller() const noexcept { return controller_; }
  /// seq of the newest trajectory taken (0 when none since start or since the last reset).
  std::uint64_t newest_trajectory_seq() const noexcept {
    return have_trajectory_ ? newest_trajectory_seq_ : 0;
  }
  /// seq of the last command returned (0 when none).
  std::uint64_t last_command_seq() const noexcept { return have_sent_ ? last_sent_ : 0; }
  const ImpedanceConfig& config() const noexcept { return config_; }

 private:
  struct FrameSlot {
    bool valid = false;  // a frame not yet commanded
    FrameSample sample;
  };
  struct TrajectorySlot {
    bool valid = false;
    bool unusable = false;  // without a frame and too far from the last one: already counted
    TrajectorySample sample;
  };

  void clear_sequence() noexcept;
  void enter_sensor_timeout() noexcept;
  const TrajectorySlot* find_trajectory(std::uint64_t seq) const noexcept;
  // The oldest frame not yet commanded (null: none).
  const FrameSlot* first_pending_frame() const noexcept;
  // The newest trajectory when its frame is missing and it is still to be commanded.
  const TrajectorySlot* orphan_trajectory() const noexcept;
  // Computes and appends one command; `reference` null: hold (or SAC).
  void command(std::uint64_t seq, std::int64_t stamp_ns, const control::MeasuredState& measured,
               const TrajectorySample* reference, Basis basis) noexcept;
  double dt_s(std::int64_t stamp_ns) const noexcept;

  ImpedanceConfig config_;
  control::Controller controller_;
  control::ControlCounters control_base_;  // controller counters before its last reset

  std::array<FrameSlot, kRingSize> frames_{};
  std::array<TrajectorySlot, kRingSize> trajectories_{};
  bool have_frame_ = false;  // a frame since start (or since the last restart/timeout)
  std::uint64_t newest_frame_seq_ = 0;
  std::int64_t last_frame_arrival_ns_ = 0;
  bool ever_frame_ = false;  // for the sensor timeout: a frame was seen at all
  bool have_trajectory_ = false;
  std::uint64_t newest_trajectory_seq_ = 0;
  bool have_sent_ = false;
  std::uint64_t last_sent_ = 0;
  bool accept_any_seq_ = false;  // after a sensor timeout: the next frame starts a new sequence
  // The measurement last given to the controller (and its frame), for dt and kFrameReused.
  bool have_measured_ = false;
  std::uint64_t measured_seq_ = 0;
  std::int64_t measured_stamp_ns_ = 0;
  control::MeasuredState measured_;

  CoreState state_ = CoreState::kWaiting;
  CoreCounters counters_;
  std::array<Command, 2 * kRingSize> out_{};
  std::size_t out_count_ = 0;
};

}  // namespace exo::impedance
