#pragma once
/// CiA 402 drive profile: the power state machine as seen through statusword (6041h) and
/// controlword (6040h), for both sides of the bus.
///
/// - `decode_statusword` maps a statusword to one of the eight states of the profile.
/// - `Cia402Master` (used by exo_can_io) computes, cycle by cycle, the controlword that walks
///   a drive to the wanted state (normally *operation enabled*), with fault reset on request.
/// - `Cia402Device` (used by exo_sim) is the drive's side: it reacts to controlwords as a
///   drive does and produces its statusword.
///
/// Transitions (numbers of CiA 402 / IEC 61800-7-201):
///   not ready -1-> switch on disabled -2(shutdown)-> ready to switch on -3(switch on)->
///   switched on -4(enable operation)-> operation enabled; 5 disable operation, 6/8 shutdown,
///   7/9/10/12 disable voltage, 7/10/11 quick stop, 16 enable operation from quick stop,
///   13 fault -> fault reaction active -14-> fault -15(fault reset, rising edge of bit 7)->
///   switch on disabled.
/// Everything here is real-time safe.

#include <cstdint>

namespace exo::can {

/// The eight states of the CiA 402 power state machine, plus kUnknown for a statusword that
/// matches none of them.
enum class Cia402State : std::uint8_t {
  kNotReadyToSwitchOn,
  kSwitchOnDisabled,
  kReadyToSwitchOn,
  kSwitchedOn,
  kOperationEnabled,
  kQuickStopActive,
  kFaultReactionActive,
  kFault,
  kUnknown,
};
const char* to_string(Cia402State state) noexcept;

/// Statusword bits.
inline constexpr std::uint16_t kSwReadyToSwitchOn = 0x0001;
inline constexpr std::uint16_t kSwSwitchedOn = 0x0002;
inline constexpr std::uint16_t kSwOperationEnabled = 0x0004;
inline constexpr std::uint16_t kSwFault = 0x0008;
inline constexpr std::uint16_t kSwVoltageEnabled = 0x0010;
inline constexpr std::uint16_t kSwQuickStop = 0x0020;  ///< 0 = quick stop active
inline constexpr std::uint16_t kSwSwitchOnDisabled = 0x0040;
inline constexpr std::uint16_t kSwWarning = 0x0080;
inline constexpr std::uint16_t kSwRemote = 0x0200;
inline constexpr std::uint16_t kSwTargetReached = 0x0400;

/// Controlword commands (bits 0 switch on, 1 enable voltage, 2 quick stop (low active),
/// 3 enable operation, 7 fault reset).
inline constexpr std::uint16_t kCwShutdown = 0x0006;
inline constexpr std::uint16_t kCwSwitchOn = 0x0007;
inline constexpr std::uint16_t kCwDisableOperation = 0x0007;
inline constexpr std::uint16_t kCwEnableOperation = 0x000F;
inline constexpr std::uint16_t kCwDisableVoltage = 0x0000;
inline constexpr std::uint16_t kCwQuickStop = 0x0002;
inline constexpr std::uint16_t kCwFaultReset = 0x0080;

/// The state a statusword reports. Real-time safe.
Cia402State decode_statusword(std::uint16_t statusword) noexcept;

/// The statusword bits 0-6 of a state (what a drive reports in it), plus voltage enabled.
std::uint16_t statusword_of(Cia402State state) noexcept;

/// Where the master wants the drive to be.
enum class Cia402Goal : std::uint8_t {
  kOperationEnabled,  ///< torque on
  kSwitchedOn,        ///< powered, torque off (disable operation)
  kSwitchOnDisabled,  ///< power stage off (disable voltage)
  kQuickStop,         ///< quick stop from operation enabled, else disable voltage
};

/// Master side: one instance per drive, stepped once per cycle with the last statusword.
class Cia402Master {
 public:
  /// Sets the goal; takes effect at the next step().
  void set_goal(Cia402Goal goal) noexcept { goal_ = goal; }
  Cia402Goal goal() const noexcept { return goal_; }
  /// Asks for one fault reset; it is sent (as a rising edge of bit 7) while the drive is in
  /// fault and cleared once the drive has left it. Without a request a fault stays a fault.
  void request_fault_reset() noexcept { reset_requested_ = true; }
  bool fault_reset_pending() const noexcept { return reset_requested_; }

  /// The controlword to send this cycle, given the statusword received last. Real-time safe.
  std::uint16_t step(std::uint16_t statusword) noexcept;
  /// State decoded at the last step().
  Cia402State state() const noexcept { return state_; }
  /// Controlword returned by the last step().
  std::uint16_t last_controlword() const noexcept { return last_cw_; }
  /// The controlword of the last step() went out on the bus. The fault-reset edge alternates
  /// on what the drive received, not on every step(): a controlword RPDO sent every Nth SYNC
  /// (the default map: every 8th) sampled an alternation of period 2 always in the same phase,
  /// and the drive never saw the edge in half of the runs (found in session 7: a drive fault
  /// stayed a fault after the operator's reset). Real-time safe.
  void on_sent() noexcept { sent_cw_ = last_cw_; }

 private:
  Cia402Goal goal_ = Cia402Goal::kOperationEnabled;
  Cia402State state_ = Cia402State::kUnknown;
  std::uint16_t last_cw_ = kCwDisableVoltage;
  std::uint16_t sent_cw_ = kCwDisableVoltage;  // the last one the drive received
  bool reset_requested_ = false;
};

/// Device side: the drive's state machine. Starts in kNotReadyToSwitchOn; step() performs
/// the automatic transitions (1: to switch on disabled, 14: fault reaction to fault).
class Cia402Device {
 public:
  /// Applies a received controlword. Real-time safe.
  void on_controlword(std::uint16_t controlword) noexcept;
  /// Automatic transitions; call once per cycle. Real-time safe.
  void step() noexcept;
  /// A fault occurs (transition 13): fault reaction active, then fault at the next step().
  void set_fault() noexcept;
  Cia402State state() const noexcept { return state_; }
  /// Statusword of the current state (with the remote bit set, as a bus-controlled drive).
  std::uint16_t statusword() const noexcept;
  /// True when the power stage applies torque (operation enabled).
  bool torque_enabled() const noexcept { return state_ == Cia402State::kOperationEnabled; }

 private:
  Cia402State state_ = Cia402State::kNotReadyToSwitchOn;
  std::uint16_t last_cw_ = 0;
};

}  // namespace exo::can
