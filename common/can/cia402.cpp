#include "can/cia402.hpp"

namespace exo::can {

const char* to_string(Cia402State state) noexcept {
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return "not_ready_to_switch_on";
    case Cia402State::kSwitchOnDisabled:
      return "switch_on_disabled";
    case Cia402State::kReadyToSwitchOn:
      return "ready_to_switch_on";
    case Cia402State::kSwitchedOn:
      return "switched_on";
    case Cia402State::kOperationEnabled:
      return "operation_enabled";
    case Cia402State::kQuickStopActive:
      return "quick_stop_active";
    case Cia402State::kFaultReactionActive:
      return "fault_reaction_active";
    case Cia402State::kFault:
      return "fault";
    case Cia402State::kUnknown:
      return "unknown";
  }
  return "unknown";
}

Cia402State decode_statusword(std::uint16_t sw) noexcept {
  // Masks and patterns of CiA 402 table "state coding": bits 0-3, 5 and 6.
  const unsigned low4_6 = sw & 0x4FU;
  const unsigned low4_5_6 = sw & 0x6FU;
  if (low4_6 == 0x00U) return Cia402State::kNotReadyToSwitchOn;
  if (low4_6 == 0x40U) return Cia402State::kSwitchOnDisabled;
  if (low4_5_6 == 0x21U) return Cia402State::kReadyToSwitchOn;
  if (low4_5_6 == 0x23U) return Cia402State::kSwitchedOn;
  if (low4_5_6 == 0x27U) return Cia402State::kOperationEnabled;
  if (low4_5_6 == 0x07U) return Cia402State::kQuickStopActive;
  if (low4_6 == 0x0FU) return Cia402State::kFaultReactionActive;
  if (low4_6 == 0x08U) return Cia402State::kFault;
  return Cia402State::kUnknown;
}

std::uint16_t statusword_of(Cia402State state) noexcept {
  switch (state) {
    case Cia402State::kNotReadyToSwitchOn:
      return 0x0000;
    case Cia402State::kSwitchOnDisabled:
      return kSwSwitchOnDisabled;
    case Cia402State::kReadyToSwitchOn:
      return kSwQuickStop | kSwVoltageEnabled | kSwReadyToSwitchOn;
    case Cia402State::kSwitchedOn:
      return kSwQuickStop | kSwVoltageEnabled | kSwSwitchedOn | kSwReadyToSwitchOn;
    case Cia402State::kOperationEnabled:
      return kSwQuickStop | kSwVoltageEnabled | kSwOperationEnabled | kSwSwitchedOn |
             kSwReadyToSwitchOn;
    case Cia402State::kQuickStopActive:
      return kSwVoltageEnabled | kSwOperationEnabled | kSwSwitchedOn | kSwReadyToSwitchOn;
    case Cia402State::kFaultReactionActive:
      return kSwVoltageEnabled | kSwFault | kSwOperationEnabled | kSwSwitchedOn |
             kSwReadyToSwitchOn;
    case Cia402State::kFault:
      return kSwFault;
    case Cia402State::kUnknown:
      return 0x0000;
  }
  return 0x0000;
}

std::uint16_t Cia402Master::step(std::uint16_t sw) noexcept {
  state_ = decode_statusword(sw);
  std::uint16_t cw = kCwDisableVoltage;
  switch (state_) {
    case Cia402State::kFault:
      // Fault reset acts on the rising edge of bit 7: alternate what the drive receives
      // (on_sent) so that the edge repeats until the drive leaves fault.
      if (reset_requested_)
        cw = (sent_cw_ & kCwFaultReset) != 0 ? kCwDisableVoltage : kCwFaultReset;
      last_cw_ = cw;
      return cw;
    case Cia402State::kFaultReactionActive:
      last_cw_ = cw;
      return cw;
    default:
      reset_requested_ = false;
      break;
  }

  switch (goal_) {
    case Cia402Goal::kOperationEnabled:
      switch (state_) {
        case Cia402State::kSwitchOnDisabled:
          cw = kCwShutdown;
          break;
        case Cia402State::kReadyToSwitchOn:
          cw = kCwSwitchOn;
          break;
        case Cia402State::kSwitchedOn:
        case Cia402State::kOperationEnabled:
          cw = kCwEnableOperation;
          break;
        default:
          cw = kCwDisableVoltage;
          break;  // not ready, quick stop, unknown: start over
      }
      break;
    case Cia402Goal::kSwitchedOn:
      switch (state_) {
        case Cia402State::kSwitchOnDisabled:
          cw = kCwShutdown;
          break;
        case Cia402State::kReadyToSwitchOn:
        case Cia402State::kSwitchedOn:
          cw = kCwSwitchOn;
          break;
        case Cia402State::kOperationEnabled:
          cw = kCwDisableOperation;
          break;
        default:
          cw = kCwDisableVoltage;
          break;
      }
      break;
    case Cia402Goal::kSwitchOnDisabled:
      cw = kCwDisableVoltage;
      break;
    case Cia402Goal::kQuickStop:
      cw = state_ == Cia402State::kOperationEnabled || state_ == Cia402State::kQuickStopActive
               ? kCwQuickStop
               : kCwDisableVoltage;
      break;
  }
  last_cw_ = cw;
  return cw;
}

void Cia402Device::on_controlword(std::uint16_t cw) noexcept {
  const bool reset_edge = (cw & kCwFaultReset) != 0 && (last_cw_ & kCwFaultReset) == 0;
  last_cw_ = cw;
  switch (state_) {
    case Cia402State::kFault:
      if (reset_edge) state_ = Cia402State::kSwitchOnDisabled;  // 15
      return;
    case Cia402State::kFaultReactionActive:
    case Cia402State::kNotReadyToSwitchOn:
    case Cia402State::kUnknown:
      return;
    default:
      break;
  }
  // Command coding of CiA 402 (bit 7 only matters in fault).
  const bool disable_voltage = (cw & 0x0002U) == 0;
  const bool quick_stop = (cw & 0x0006U) == 0x0002U;
  const bool shutdown = (cw & 0x0007U) == 0x0006U;
  const bool switch_on = (cw & 0x000FU) == 0x0007U;
  const bool enable_operation = (cw & 0x000FU) == 0x000FU;

  switch (state_) {
    case Cia402State::kSwitchOnDisabled:
      if (shutdown) state_ = Cia402State::kReadyToSwitchOn;  // 2
      break;
    case Cia402State::kReadyToSwitchOn:
      if (switch_on)
        state_ = Cia402State::kSwitchedOn;  // 3
      else if (enable_operation)
        state_ = Cia402State::kOperationEnabled;  // 3 + 4
      else if (disable_voltage || quick_stop)
        state_ = Cia402State::kSwitchOnDisabled;  // 7
      break;
    case Cia402State::kSwitchedOn:
      if (enable_operation)
        state_ = Cia402State::kOperationEnabled;  // 4
      else if (shutdown)
        state_ = Cia402State::kReadyToSwitchOn;  // 6
      else if (disable_voltage || quick_stop)
        state_ = Cia402State::kSwitchOnDisabled;  // 10
      break;
    case Cia402State::kOperationEnabled:
      if (switch_on)
        state_ = Cia402State::kSwitchedOn;  // 5
      else if (shutdown)
        state_ = Cia402State::kReadyToSwitchOn;  // 8
      else if (disable_voltage)
        state_ = Cia402State::kSwitchOnDisabled;  // 9
      else if (quick_stop)
        state_ = Cia402State::kQuickStopActive;  // 11
      break;
    case Cia402State::kQuickStopActive:
      if (disable_voltage)
        state_ = Cia402State::kSwitchOnDisabled;  // 12
      else if (enable_operation)
        state_ = Cia402State::kOperationEnabled;  // 16
      break;
    default:
      break;
  }
}

void Cia402Device::step() noexcept {
  if (state_ == Cia402State::kNotReadyToSwitchOn)
    state_ = Cia402State::kSwitchOnDisabled;  // 1
  else if (state_ == Cia402State::kFaultReactionActive)
    state_ = Cia402State::kFault;  // 14
}

void Cia402Device::set_fault() noexcept {
  if (state_ != Cia402State::kFault) state_ = Cia402State::kFaultReactionActive;  // 13
}

std::uint16_t Cia402Device::statusword() const noexcept {
  return static_cast<std::uint16_t>(statusword_of(state_) | kSwRemote);
}

}  // namespace exo::can
