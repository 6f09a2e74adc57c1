#pragma once
/// The last safety authority before the drives (exo_can_io): every torque that reaches a
/// drive passes SafetyGate::apply() in the cycle it is sent.
///
///  - Freshness: a JointCommand carries the `seq` of the SensorFrame it was computed from. In
///    cycle n (about to send SYNC n) the command for frame n-1 is on time; one for n-2 is late
///    and still used (counted); anything older, or no command at all, is stale: the gate
///    commands the safe state. So a controller that dies is replaced by the safe state within
///    `command_timeout_cycles` (default 2) periods.
///  - Validity: a NaN or infinite torque puts the gate into the safe state at once.
///  - Limits: torque clamped to +-torque_limit per joint; at a joint soft limit no torque that
///    drives further past it passes (the component towards the limit is removed).
///  - Safe state: zero torque, or pure damping -D qd (config); the damping is itself clamped
///    and limited the same way, so the safe state never exceeds the limits either.
///  - Re-arm: after `rearm_good_commands` consecutive fresh valid commands (policy
///    kAfterGoodCommands) or only after request_rearm() (policy kExplicit; kExplicitAtStart
///    for the first arming only).
/// Real-time safe: apply() is noexcept, allocates nothing and takes no lock.

#include <cstdint>

#include "config/config.hpp"
#include "core/joints.hpp"

namespace exo::io {

enum class SafeStateKind : std::uint8_t { kZeroTorque, kDamping };
/// kExplicitAtStart: the first arming after the process started needs the operator's request
/// (a restarted exo_can_io, by systemd or anyone, gives no torque until someone says so); later
/// safe entries re-arm after the good commands as kAfterGoodCommands.
enum class RearmPolicy : std::uint8_t { kAfterGoodCommands, kExplicit, kExplicitAtStart };

struct SafetyConfig {
  JointVector torque_limit_nm = JointVector::Constant(40.0);  ///< |tau| <= this [N m]
  JointVector q_min_rad = (JointVector() << -0.5, 0.0, -0.5, 0.0).finished();  ///< soft limits
  JointVector q_max_rad = (JointVector() << 1.6, 2.0, 1.6, 2.0).finished();
  SafeStateKind safe_state = SafeStateKind::kZeroTorque;
  JointVector damping_nm_s_per_rad = JointVector::Constant(2.0);  ///< safe state kDamping
  int command_timeout_cycles = 2;                                 ///< older than this -> safe state
  RearmPolicy rearm = RearmPolicy::kAfterGoodCommands;
  int rearm_good_commands = 20;

  /// Keys: torque_limit_nm [4], q_min_rad [4], q_max_rad [4], safe_state (zero_torque |
  /// damping), damping_nm_s_per_rad [4], command_timeout_cycles, rearm (after_good_commands |
  /// explicit | explicit_at_start), rearm_good_commands. `hard_torque_limit_nm` is the drives' own
  /// limit: a configured torque limit above it is refused. Throws ConfigError.
  static SafetyConfig from_config(const config::Node& node,
                                  const JointVector& hard_torque_limit_nm);
};

/// Why the gate is in its safe state (the first reason since it was last armed).
enum class SafeReason : std::uint8_t {
  kNone,
  kStartup,    ///< no command has been good yet
  kStale,      ///< the newest command is older than command_timeout_cycles
  kNonFinite,  ///< a command held NaN or infinity
  kRequested,  ///< enter_safe() from the service (drive fault, shutdown ...)
};
const char* to_string(SafeReason r) noexcept;

struct SafetyCounters {
  std::uint64_t cycles = 0;
  std::uint64_t fresh = 0;          ///< commands for the previous frame
  std::uint64_t late = 0;           ///< used, but one cycle late
  std::uint64_t stale = 0;          ///< cycles in which the newest command was too old / missing
  std::uint64_t non_finite = 0;     ///< commands with NaN or infinity
  std::uint64_t clamped = 0;        ///< joint torques clamped to the limit
  std::uint64_t limit_blocked = 0;  ///< joint torques removed at a soft limit
  std::uint64_t safe_entries = 0;   ///< transitions into the safe state
  std::uint64_t rearms = 0;         ///< transitions back to passing commands
};

/// One command as the gate sees it.
struct GateCommand {
  std::uint64_t seq = 0;  ///< seq of the SensorFrame it was computed from
  JointVector torque_nm = JointVector::Zero();
};

class SafetyGate {
 public:
  explicit SafetyGate(const SafetyConfig& config) noexcept : config_(config) {}

  /// The torque to send before SYNC `cycle`, given the newest command received (nullptr: none
  /// yet) and the last measured state. Real-time safe.
  JointVector apply(std::uint64_t cycle, const GateCommand* newest, const JointVector& q,
                    const JointVector& qd) noexcept;

  /// Forces the safe state (a drive fault, a missing node, shutdown). Real-time safe.
  void enter_safe(SafeReason reason) noexcept;
  /// Operator request: re-arm (policy kExplicit) at the next fresh valid command.
  void request_rearm() noexcept { rearm_requested_ = true; }

  bool safe() const noexcept { return safe_; }
  SafeReason reason() const noexcept { return reason_; }
  const SafetyCounters& counters() const noexcept { return counters_; }
  const SafetyConfig& config() const noexcept { return config_; }

  /// Clamps to the torque limit and removes torque beyond the soft limits; counts. Real-time
  /// safe. Exposed for tests and for the last step of the safe state.
  JointVector limit(const JointVector& torque, const JointVector& q) noexcept;

 private:
  JointVector safe_torque(const JointVector& q, const JointVector& qd) noexcept;

  SafetyConfig config_;
  bool safe_ = true;
  SafeReason reason_ = SafeReason::kStartup;
  int good_streak_ = 0;
  bool rearm_requested_ = false;
  SafetyCounters counters_;
};

}  // namespace exo::io
