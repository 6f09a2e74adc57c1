#include "io/device_emulator.hpp"

#include <stdexcept>

#include "rt/clock.hpp"

namespace exo::io {

DeviceEmulator::DeviceEmulator(const can::FrameMap& map, std::vector<can::CanBus*> buses,
                               sim::Simulator& sim)
    : map_(map), buses_(std::move(buses)), sim_(sim) {
  if (buses_.size() != map_.buses().size()) {
    throw std::invalid_argument("DeviceEmulator: one bus per frame-map bus expected");
  }
  drive_node_.fill(-1);
  for (const can::DriveSpec& d : map_.drives()) {
    has_drive_[d.joint] = true;
    drive_node_[d.joint] = static_cast<int>(nodes_.size());
    nodes_.push_back(Node{d.node_id, d.bus, d.heartbeat_period_ms});
  }
  for (const can::SensorSpec& s : map_.sensors()) {
    nodes_.push_back(Node{s.node_id, s.bus, s.heartbeat_period_ms});
  }
  // Which node sends each TPDO: predefined COB-IDs end in the node id.
  pdo_node_.assign(map_.pdos().size(), -1);
  for (std::size_t i = 0; i < map_.pdos().size(); ++i) {
    const can::PdoSpec& pdo = map_.pdos()[i];
    if (pdo.direction != can::PdoDirection::kTpdo) continue;
    for (std::size_t n = 0; n < nodes_.size(); ++n) {
      if (nodes_[n].bus == pdo.bus && (pdo.cob_id & 0x7F) == nodes_[n].id && !pdo.extended) {
        pdo_node_[i] = static_cast<std::int16_t>(n);
      }
    }
  }
}

DeviceEmulator::Node* DeviceEmulator::find(std::uint8_t id, std::size_t bus) noexcept {
  for (Node& n : nodes_) {
    if (n.id == id && n.bus == bus) return &n;
  }
  return nullptr;
}

can::NmtState DeviceEmulator::nmt_state(std::uint8_t node) const noexcept {
  for (const Node& n : nodes_) {
    if (n.id == node) return n.nmt;
  }
  return can::NmtState::kStopped;
}

void DeviceEmulator::send(std::size_t bus, const can::CanFrame& frame) noexcept {
  if (buses_[bus]->send(frame)) {
    ++counters_.frames_out;
  } else {
    ++counters_.send_failures;
  }
}

void DeviceEmulator::boot(std::int64_t now_ns) noexcept {
  for (Node& n : nodes_) {
    n.nmt = can::NmtState::kBootUp;
    if (!n.silent) send(n.bus, can::encode_heartbeat({n.id, can::NmtState::kBootUp}));
    n.nmt = can::NmtState::kPreOperational;
    n.next_heartbeat_ns = now_ns;
    n.sync_count = 0;
    n.error_code = 0;
  }
  for (auto& d : drives_) d = can::Cia402Device{};
  torque_at_drives_.setZero();
  last_rpdo_ns_.fill(0);
  rpdo_timed_out_.fill(false);
}

void DeviceEmulator::inject_heartbeat_stop(std::uint8_t node) noexcept {
  for (Node& n : nodes_) {
    if (n.id == node) n.silent = true;
  }
}

void DeviceEmulator::send_emcy(const Node& n, std::uint16_t code) noexcept {
  if (n.silent) return;
  can::EmcyMessage e;
  e.node = n.id;
  e.error_code = code;
  e.error_register = code != 0 ? 0x01 : 0x00;  // generic error bit
  send(n.bus, can::encode_emcy(e));
}

void DeviceEmulator::inject_emcy(std::uint8_t node, std::uint16_t code) noexcept {
  for (Node& n : nodes_) {
    if (n.id != node) continue;
    n.error_code = code;
    send_emcy(n, code);
  }
}

void DeviceEmulator::inject_drive_fault(std::size_t joint, std::uint16_t emcy_code) noexcept {
  if (joint >= kJoints || !has_drive_[joint]) return;
  drives_[joint].set_fault();
  inject_emcy(nodes_[static_cast<std::size_t>(drive_node_[joint])].id, emcy_code);
}

void DeviceEmulator::check_rpdo_deadlines(std::int64_t now_ns) noexcept {
  if (rpdo_timeout_ns_ <= 0) return;
  bool dropped = false;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!has_drive_[j]) continue;
    if (!drives_[j].torque_enabled()) {
      last_rpdo_ns_[j] = 0;  // monitoring starts with the first RPDO once enabled
      continue;
    }
    if (last_rpdo_ns_[j] == 0 || now_ns - last_rpdo_ns_[j] <= rpdo_timeout_ns_) continue;
    drives_[j].on_controlword(0x0000);  // disable voltage: switch-on disabled, no torque
    received_.target_torque_nm[j] = 0.0;
    rpdo_timed_out_[j] = true;
    last_rpdo_ns_[j] = 0;
    ++counters_.rpdo_timeouts;
    dropped = true;
    send_emcy(nodes_[static_cast<std::size_t>(drive_node_[j])], kEmcyRpdoTimeout);
  }
  if (!dropped) return;
  // The torque of the disabled drives goes to zero now, not at a SYNC that may never come.
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (has_drive_[j] && !drives_[j].torque_enabled()) torque_at_drives_[static_cast<int>(j)] = 0.0;
  }
  sim_.set_torque_command(torque_at_drives_);
}

void DeviceEmulator::tick(std::int64_t now_ns) noexcept {
  check_rpdo_deadlines(now_ns);
  for (auto& d : drives_) d.step();
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (has_drive_[j]) sim_.set_drive_enabled(j, drives_[j].torque_enabled());
  }
  for (Node& n : nodes_) {
    if (n.silent || n.heartbeat_period_ms == 0 || now_ns < n.next_heartbeat_ns) continue;
    send(n.bus, can::encode_heartbeat({n.id, n.nmt}));
    n.next_heartbeat_ns = now_ns + static_cast<std::int64_t>(n.heartbeat_period_ms) * rt::kNsPerMs;
  }
}

void DeviceEmulator::fill_feedback() noexcept {
  const sim::SensorOutputs& s = sim_.sensors();
  for (std::size_t j = 0; j < kJoints; ++j) {
    const int i = static_cast<int>(j);
    image_.position_rad[j] = s.q_rad[i];
    image_.torque_nm[j] = s.torque_nm[i];
    image_.cuff_force_n[j] = s.cuff_force_n[i];
    image_.statusword[j] = drives_[j].statusword();
  }
  for (std::size_t l = 0; l < kLegs; ++l) {
    image_.heel_contact[l] = s.heel_contact[l];
    image_.toe_contact[l] = s.toe_contact[l];
    image_.incline_rad[l] = s.incline_rad[l];
  }
}

bool DeviceEmulator::pdo_sender_active(std::size_t pdo) const noexcept {
  // A sensor that dropped out sends nothing: every signal of the PDO must be valid.
  const sim::SensorValidity& v = sim_.sensors().valid;
  for (const can::SignalSpec& sig : map_.signals_of(map_.pdos()[pdo])) {
    const std::size_t k = sig.index;
    switch (sig.target) {
      case can::SignalTarget::kPositionActual:
      case can::SignalTarget::kVelocityActual:
        if (k < kJoints && !v.encoder[k]) return false;
        break;
      case can::SignalTarget::kTorqueActual:
        if (k < kJoints && !v.torque[k]) return false;
        break;
      case can::SignalTarget::kCuffForce:
        if (k < kJoints && !v.cuff_force[k]) return false;
        break;
      case can::SignalTarget::kHeelContact:
        if (k < kLegs && !v.heel_switch[k]) return false;
        break;
      case can::SignalTarget::kToeContact:
        if (k < kLegs && !v.toe_switch[k]) return false;
        break;
      case can::SignalTarget::kIncline:
        if (k < kLegs && !v.inclinometer[k]) return false;
        break;
      default:
        break;
    }
  }
  return true;
}

void DeviceEmulator::on_sync(std::size_t bus, std::uint8_t counter) noexcept {
  ++counters_.syncs;
  // RPDOs received before this SYNC take effect now (CiA 402 cyclic synchronous mode).
  JointVector torque = JointVector::Zero();
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!has_drive_[j] ||
        static_cast<std::size_t>(nodes_[static_cast<std::size_t>(drive_node_[j])].bus) != bus)
      continue;
    const Node& n = nodes_[static_cast<std::size_t>(drive_node_[j])];
    if (n.nmt != can::NmtState::kOperational || n.silent) continue;
    if ((received_.command_mask & can::mask_bit(can::SignalTarget::kControlword, j)) != 0) {
      const bool was_fault = drives_[j].state() == can::Cia402State::kFault;
      drives_[j].on_controlword(received_.controlword[j]);
      // Reset out of fault: the drive's error is acknowledged and gone.
      if (was_fault && drives_[j].state() != can::Cia402State::kFault)
        nodes_[static_cast<std::size_t>(drive_node_[j])].error_code = 0;
    }
    torque[static_cast<int>(j)] = drives_[j].torque_enabled() ? received_.target_torque_nm[j] : 0.0;
  }
  bool bus_has_drives = false;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (has_drive_[j] && nodes_[static_cast<std::size_t>(drive_node_[j])].bus == bus)
      bus_has_drives = true;
  }
  if (bus_has_drives) {
    ++counters_.actuator_syncs;
    counters_.last_actuator_sync_counter = counter;
    // Only the drives on this bus take the new command.
    for (std::size_t j = 0; j < kJoints; ++j) {
      if (has_drive_[j] && nodes_[static_cast<std::size_t>(drive_node_[j])].bus == bus)
        torque_at_drives_[static_cast<int>(j)] = torque[static_cast<int>(j)];
    }
    sim_.set_torque_command(torque_at_drives_);
    if (!torque_at_drives_.isZero(0.0)) counters_.last_torque_sync = counters_.actuator_syncs;
    received_.command_mask = 0;
  }
  fill_feedback();
  for (Node& n : nodes_) {
    if (n.bus == bus && n.nmt == can::NmtState::kOperational && !n.silent) ++n.sync_count;
  }
  for (std::size_t i = 0; i < map_.pdos().size(); ++i) {
    const can::PdoSpec& pdo = map_.pdos()[i];
    if (pdo.bus != bus || pdo.direction != can::PdoDirection::kTpdo) continue;
    const std::int16_t ni = pdo_node_[i];
    if (ni < 0) continue;
    const Node& n = nodes_[static_cast<std::size_t>(ni)];
    if (n.nmt != can::NmtState::kOperational || n.silent) continue;
    // The node's own SYNC count decides, as a real device's transmission type does.
    if ((n.sync_count - 1) % pdo.every_n_sync != pdo.sync_offset % pdo.every_n_sync) continue;
    if (!pdo_sender_active(i)) continue;
    can::CanFrame frame;
    if (map_.encode(i, image_, frame) != can::EncodeStatus::kUnknownPdo) send(bus, frame);
  }
}

void DeviceEmulator::on_frame(std::size_t bus, const can::CanFrame& frame,
                              std::int64_t now_ns) noexcept {
  ++counters_.frames_in;
  if (frame.is_error() || frame.is_remote()) return;
  if (!frame.is_extended()) {
    const can::CobClass cls = can::classify(frame);
    if (cls.function == can::CobFunction::kNmt) {
      auto m = can::decode_nmt(frame);
      if (!m) {
        ++counters_.decode_errors;
        return;
      }
      ++counters_.nmt;
      for (Node& n : nodes_) {
        if (n.bus != bus || (m->node != 0 && m->node != n.id)) continue;
        switch (m->command) {
          case can::NmtCommand::kStart:
            if (n.nmt != can::NmtState::kOperational) n.sync_count = 0;
            n.nmt = can::NmtState::kOperational;
            break;
          case can::NmtCommand::kStop:
            n.nmt = can::NmtState::kStopped;
            break;
          case can::NmtCommand::kEnterPreOperational:
            n.nmt = can::NmtState::kPreOperational;
            break;
          case can::NmtCommand::kResetNode:
          case can::NmtCommand::kResetCommunication:
            n.nmt = can::NmtState::kPreOperational;
            if (!n.silent) send(n.bus, can::encode_heartbeat({n.id, can::NmtState::kBootUp}));
            break;
        }
      }
      return;
    }
    if (cls.function == can::CobFunction::kSync) {
      const auto sync = can::decode_sync(frame);
      on_sync(bus, sync ? sync.value().counter.value_or(0) : std::uint8_t{0});
      return;
    }
  }
  const can::DecodeStatus st = map_.decode(bus, frame, received_);
  if (st == can::DecodeStatus::kOk) {
    ++counters_.rpdos;
    for (std::size_t j = 0; j < kJoints; ++j) {
      if (!has_drive_[j] ||
          (received_.command_mask & can::mask_bit(can::SignalTarget::kTargetTorque, j)) == 0)
        continue;
      last_rpdo_ns_[j] = now_ns;
      if (rpdo_timed_out_[j]) {
        rpdo_timed_out_[j] = false;
        // The communication error is gone; an error the node still has is said again
        // instead of 0000h, which would tell the master that every error is gone.
        const Node& n = nodes_[static_cast<std::size_t>(drive_node_[j])];
        send_emcy(n, n.error_code != 0 ? n.error_code : kEmcyErrorReset);
      }
    }
  } else {
    ++counters_.decode_errors;
  }
}

}  // namespace exo::io
