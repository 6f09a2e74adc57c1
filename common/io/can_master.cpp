#include "io/can_master.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "rt/clock.hpp"

namespace exo::io {

MasterConfig MasterConfig::from_config(const config::Node& n) {
  MasterConfig c;
  c.heartbeat_timeout_factor =
      n.get_or_in("heartbeat_timeout_factor", c.heartbeat_timeout_factor, 1.1, 20.0);
  c.startup_grace_ms = n.get_or_in<std::int64_t>("startup_grace_ms", c.startup_grace_ms, 0, 60'000);
  c.velocity_cutoff_hz = n.get_or_in("velocity_cutoff_hz", c.velocity_cutoff_hz, 1.0, 500.0);
  c.sync_counter = n.get_or("sync_counter", c.sync_counter);
  return c;
}

CanMaster::CanMaster(const can::FrameMap& map, const MasterConfig& config,
                     std::vector<can::CanBus*> buses)
    : map_(map), config_(config), buses_(std::move(buses)) {
  if (buses_.size() != map_.buses().size()) {
    throw std::invalid_argument("CanMaster: one bus per frame-map bus expected");
  }
  for (const can::DriveSpec& d : map_.drives()) {
    has_drive_[d.joint] = true;
    torque_lsb_nm_[d.joint] = d.rated_torque_nm / d.torque_per_rated;
    nodes_.push_back(NodeHealth{d.node_id, d.bus, d.heartbeat_period_ms});
  }
  for (const can::SensorSpec& s : map_.sensors()) {
    nodes_.push_back(NodeHealth{s.node_id, s.bus, s.heartbeat_period_ms});
  }
  for (std::size_t i = 0; i < map_.pdos().size(); ++i) {
    const can::PdoSpec& pdo = map_.pdos()[i];
    if (pdo.direction != can::PdoDirection::kTpdo) continue;
    tpdo_pdos_.push_back(static_cast<std::uint16_t>(i));
    for (const can::SignalSpec& s : map_.signals_of(pdo)) {
      if (s.target == can::SignalTarget::kVelocityActual) map_has_velocity_ = true;
    }
  }
  if (tpdo_pdos_.size() > 64) {
    throw std::invalid_argument("CanMaster: more than 64 TPDOs in the frame map");
  }
  tpdo_bus_mask_.assign(buses_.size(), 0);
  for (std::size_t k = 0; k < tpdo_pdos_.size(); ++k) {
    const std::size_t bus = map_.pdos()[tpdo_pdos_[k]].bus;
    if (bus < tpdo_bus_mask_.size()) tpdo_bus_mask_[bus] |= std::uint64_t{1} << k;
  }
}

void CanMaster::send(std::size_t bus, const can::CanFrame& frame) noexcept {
  const can::CanStatus st = buses_[bus]->send(frame);
  if (st) {
    ++counters_.frames_out;
  } else {
    ++counters_.send_failures;
  }
}

void CanMaster::start(std::int64_t now_ns) noexcept {
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    send(b, can::encode_nmt({can::NmtCommand::kStart, 0}));
  }
  start_ns_ = now_ns;
  started_ = true;
}

void CanMaster::set_drive_goal(can::Cia402Goal goal) noexcept {
  for (auto& m : cia402_) m.set_goal(goal);
}

void CanMaster::request_fault_reset() noexcept {
  for (auto& m : cia402_) m.request_fault_reset();
  for (NodeHealth& n : nodes_) n.emcy_code = 0;
}

JointVector CanMaster::position() const noexcept {
  JointVector q;
  for (std::size_t j = 0; j < kJoints; ++j) q[static_cast<int>(j)] = image_.position_rad[j];
  return q;
}

std::uint64_t CanMaster::send_commands_and_sync(const JointVector& torque_nm,
                                                std::int64_t now_ns) noexcept {
  ++seq_;
  ++counters_.cycles;
  for (std::size_t j = 0; j < kJoints; ++j) {
    // Rounded toward zero to the drive's torque resolution, so the value on the wire never
    // exceeds the torque the safety gate passed (rounding to nearest could add half a step).
    const double lsb = torque_lsb_nm_[j];
    const double t = has_drive_[j] ? torque_nm[static_cast<int>(j)] : 0.0;
    image_.target_torque_nm[j] = lsb > 0.0 ? std::trunc(t / lsb) * lsb : t;
    image_.controlword[j] = cia402_[j].step(image_.statusword[j]);
  }
  // RPDOs first: the drives apply what they hold at the SYNC that follows. The whole burst
  // costs the devices one wake-up per bus (the virtual bus; SocketCAN ignores the hold).
  for (auto* bus : buses_) bus->hold_wakeups();
  for (std::size_t i = 0; i < map_.pdos().size(); ++i) {
    const can::PdoSpec& pdo = map_.pdos()[i];
    if (pdo.direction != can::PdoDirection::kRpdo || !pdo.due(seq_)) continue;
    can::CanFrame frame;
    const can::EncodeStatus st = map_.encode(i, image_, frame);
    if (st == can::EncodeStatus::kSaturated || st == can::EncodeStatus::kNonFinite) {
      ++counters_.saturated;
    }
    if (st == can::EncodeStatus::kUnknownPdo) continue;
    send(pdo.bus, frame);
    // The drives whose controlword went out with it (the fault-reset edge alternates on that).
    for (const can::SignalSpec& sig : map_.signals_of(pdo)) {
      if (sig.target == can::SignalTarget::kControlword && sig.index < kJoints)
        cia402_[sig.index].on_sent();
    }
  }
  can::SyncMessage sync;
  if (config_.sync_counter) sync.counter = static_cast<std::uint8_t>(1 + (seq_ - 1) % 240);
  const can::CanFrame sync_frame = can::encode_sync(sync);
  sync_ns_ = now_ns;
  for (std::size_t b = 0; b < buses_.size(); ++b) send(b, sync_frame);
  for (auto* bus : buses_) bus->release_wakeups();

  // Only the every-SYNC TPDOs are waited for: a device counts SYNCs from when it became
  // operational, so the phase of an every-Nth PDO is the device's, not ours.
  expected_mask_ = 0;
  for (std::size_t k = 0; k < tpdo_pdos_.size(); ++k) {
    if (map_.pdos()[tpdo_pdos_[k]].every_n_sync == 1) expected_mask_ |= std::uint64_t{1} << k;
  }
  arrived_mask_ = 0;
  image_.feedback_mask = 0;
  return seq_;
}

NodeHealth* CanMaster::node(std::size_t bus, std::uint8_t id) noexcept {
  for (NodeHealth& n : nodes_) {
    if (n.node == id && n.bus == bus) return &n;
  }
  return nullptr;
}

void CanMaster::handle(std::size_t bus, const can::CanFrame& frame, std::int64_t now_ns) noexcept {
  ++counters_.frames_in;
  if (!frame.is_error() && !frame.is_extended() && !frame.is_remote()) {
    const can::CobClass cls = can::classify(frame);
    if (cls.function == can::CobFunction::kHeartbeat) {
      if (auto hb = can::decode_heartbeat(frame)) {
        if (NodeHealth* n = node(bus, hb->node)) {
          n->seen = true;
          n->nmt = hb->state;
          n->last_heartbeat_ns = now_ns;
          ++counters_.heartbeats;
          // A node that boots again (power cycle) needs its NMT start again.
          if (hb->state == can::NmtState::kBootUp || hb->state == can::NmtState::kPreOperational) {
            send(bus, can::encode_nmt({can::NmtCommand::kStart, hb->node}));
          }
        }
      } else {
        ++counters_.decode_errors;
      }
      return;
    }
    if (cls.function == can::CobFunction::kEmcy) {
      if (auto e = can::decode_emcy(frame)) {
        if (NodeHealth* n = node(bus, e->node)) {
          n->emcy_code = e->error_code;
          ++n->emcy_count;
        }
        ++counters_.emcy;
      } else {
        ++counters_.decode_errors;
      }
      return;
    }
    if (cls.function == can::CobFunction::kSync || cls.function == can::CobFunction::kNmt) {
      return;  // our own kind of traffic (another master would be a configuration error)
    }
  }
  const can::DecodeStatus st = map_.decode(bus, frame, image_);
  if (st != can::DecodeStatus::kOk) {
    ++counters_.decode_errors;
    return;
  }
  const std::uint16_t pdo = map_.find_pdo(bus, frame.id, frame.is_extended());
  for (std::size_t k = 0; k < tpdo_pdos_.size(); ++k) {
    if (tpdo_pdos_[k] == pdo) arrived_mask_ |= std::uint64_t{1} << k;
  }
}

void CanMaster::update_health(std::int64_t now_ns) noexcept {
  if (!started_ || now_ns - start_ns_ < config_.startup_grace_ms * rt::kNsPerMs) return;
  for (NodeHealth& n : nodes_) {
    if (n.heartbeat_period_ms == 0) continue;
    const auto timeout = static_cast<std::int64_t>(config_.heartbeat_timeout_factor *
                                                   static_cast<double>(n.heartbeat_period_ms) *
                                                   static_cast<double>(rt::kNsPerMs));
    n.missing = !n.seen || now_ns - n.last_heartbeat_ns > timeout;
  }
}

void CanMaster::update_velocity(std::int64_t now_ns) noexcept {
  if (map_has_velocity_) {
    for (std::size_t j = 0; j < kJoints; ++j)
      velocity_[static_cast<int>(j)] = image_.velocity_rad_s[j];
    return;
  }
  bool all_positions = true;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (has_drive_[j] &&
        (image_.feedback_mask & can::mask_bit(can::SignalTarget::kPositionActual, j)) == 0) {
      all_positions = false;
    }
  }
  if (!all_positions) return;  // hold the last estimate over a lost TPDO
  const JointVector q = position();
  if (have_last_position_) {
    const double dt = rt::ns_to_s(now_ns - last_position_ns_);
    if (dt > 0.0 && dt < 0.1) {
      const JointVector raw = (q - last_position_) / dt;
      // First-order low-pass, discretised exactly for the measured interval.
      const double alpha = 1.0 - std::exp(-2.0 * M_PI * config_.velocity_cutoff_hz * dt);
      velocity_ += alpha * (raw - velocity_);
    }
  }
  last_position_ = q;
  last_position_ns_ = now_ns;
  have_last_position_ = true;
}

bool CanMaster::collect(std::int64_t deadline_ns) noexcept {
  using std::chrono::nanoseconds;
  for (;;) {
    bool any = false;
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      // Drain without waiting; the wait happens below on the first bus.
      while (true) {
        auto r = buses_[b]->receive(nanoseconds(0));
        if (!r) break;
        handle(b, r.value(), rt::now_ns());
        any = true;
      }
    }
    if ((arrived_mask_ & expected_mask_) == expected_mask_) break;
    const std::int64_t now = rt::now_ns();
    if (now >= deadline_ns) break;
    if (!any) {
      // Wait, until the deadline, on a bus whose TPDOs are still missing: the cycle needs that
      // bus's frames anyway, and what arrives on the others meanwhile is drained afterwards.
      // (Short slices on one bus cost a wake-up each on a virtualised CPU.)
      std::size_t wait_bus = 0;
      for (std::size_t b = 0; b < buses_.size(); ++b) {
        const std::uint64_t m = expected_mask_ & tpdo_bus_mask_[b];
        if ((arrived_mask_ & m) != m) {
          wait_bus = b;
          break;
        }
      }
      auto r = buses_[wait_bus]->receive(nanoseconds(deadline_ns - now));
      if (r) handle(wait_bus, r.value(), rt::now_ns());
    }
  }
  const bool complete = (arrived_mask_ & expected_mask_) == expected_mask_;
  if (!complete) ++counters_.incomplete_cycles;
  update_velocity(sync_ns_);
  update_health(rt::now_ns());
  return complete;
}

bool CanMaster::drives_enabled() const noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (has_drive_[j] && cia402_[j].state() != can::Cia402State::kOperationEnabled) return false;
  }
  return true;
}

bool CanMaster::faulted() const noexcept {
  for (const NodeHealth& n : nodes_) {
    if (n.missing || n.emcy_code != 0) return true;
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!has_drive_[j]) continue;
    const can::Cia402State s = cia402_[j].state();
    if (s == can::Cia402State::kFault || s == can::Cia402State::kFaultReactionActive) return true;
  }
  return false;
}

}  // namespace exo::io
