#include "impedance_core.hpp"

#include <algorithm>
#include <cmath>

namespace exo::impedance {

namespace {

constexpr std::size_t slot_of(std::uint64_t seq) noexcept {
  static_assert((kRingSize & (kRingSize - 1)) == 0, "kRingSize must be a power of two");
  return static_cast<std::size_t>(seq & (kRingSize - 1));
}

void add(control::ControlCounters& to, const control::ControlCounters& c) noexcept {
  to.cycles += c.cycles;
  to.rejected_measurements += c.rejected_measurements;
  to.rejected_references += c.rejected_references;
  to.missing_references += c.missing_references;
  to.clamped_gains += c.clamped_gains;
  to.invalid_dt += c.invalid_dt;
  to.non_finite_outputs += c.non_finite_outputs;
  to.saturated_cycles += c.saturated_cycles;
  to.mode_switches += c.mode_switches;
}

}  // namespace

const char* to_string(CoreState s) noexcept {
  switch (s) {
    case CoreState::kWaiting:
      return "waiting";
    case CoreState::kTracking:
      return "tracking";
    case CoreState::kBridging:
      return "bridging";
    case CoreState::kHold:
      return "hold";
    case CoreState::kSensorTimeout:
      return "sensor_timeout";
  }
  return "?";
}

ImpedanceConfig ImpedanceConfig::from_config(const config::Node& root) {
  ImpedanceConfig c;
  if (auto n = root.child_if("control")) c.control = control::ControlConfig::from_config(*n);
  if (auto n = root.child_if("impedance")) {
    const auto wait_us = n->get_or_in<std::int64_t>("trajectory_wait_us", 500, 0, 5000);
    // A wait of a whole period or more makes every late trajectory a late command at
    // exo_can_io, and two in a row its safe state.
    if (static_cast<double>(wait_us) * 1e-6 >= c.control.nominal_period_s) {
      n->fail("trajectory_wait_us", "must be below control.nominal_period_s (" +
                                        std::to_string(c.control.nominal_period_s * 1e6) +
                                        " us): a longer wait starves exo_can_io");
    }
    c.trajectory_wait_ns = wait_us * 1000;
    c.max_trajectory_age_cycles = n->get_or_in<std::uint64_t>(
        "max_trajectory_age_cycles", c.max_trajectory_age_cycles, 0, kRingSize - 1);
    const auto frame_wait_us = n->get_or_in<std::int64_t>("frame_wait_us", 100, 0, 5000);
    if (static_cast<double>(frame_wait_us) * 1e-6 >= c.control.nominal_period_s) {
      n->fail("frame_wait_us", "must be below control.nominal_period_s");
    }
    c.frame_wait_ns = frame_wait_us * 1000;
    c.max_frame_age_cycles = n->get_or_in<std::uint64_t>("max_frame_age_cycles",
                                                         c.max_frame_age_cycles, 0, kRingSize - 1);
    const auto timeout_ms = n->get_or_in<double>("sensor_timeout_ms", 10.0, 1.0, 10'000.0);
    if (timeout_ms * 1e-3 < 2.0 * c.control.nominal_period_s) {
      n->fail("sensor_timeout_ms", "must be at least two control.nominal_period_s");
    }
    c.sensor_timeout_ns = static_cast<std::int64_t>(std::llround(timeout_ms * 1e6));
  }
  return c;
}

ImpedanceCore::ImpedanceCore(const ImpedanceConfig& config)
    : config_(config), controller_(config.control) {}

control::ControlCounters ImpedanceCore::control_counters() const noexcept {
  control::ControlCounters c = control_base_;
  add(c, controller_.counters());
  return c;
}

void ImpedanceCore::clear_sequence() noexcept {
  for (FrameSlot& s : frames_) s.valid = false;
  for (TrajectorySlot& s : trajectories_) s.valid = false;
  have_frame_ = false;
  have_trajectory_ = false;
  have_sent_ = false;
  have_measured_ = false;
}

void ImpedanceCore::enter_sensor_timeout() noexcept {
  // Zero torque with a zero command: when frames return, the controller ramps in from zero
  // (Controller::reset(); its counters are kept in control_base_).
  add(control_base_, controller_.counters());
  controller_.reset();
  for (FrameSlot& s : frames_) s.valid = false;
  for (TrajectorySlot& s : trajectories_) s.valid = false;
  have_frame_ = false;
  have_trajectory_ = false;
  have_measured_ = false;
  accept_any_seq_ = true;
  state_ = CoreState::kSensorTimeout;
  ++counters_.sensor_timeouts;
}

// A restart must be told apart within what the rings hold.
static_assert(kSeqRestartGap <= kRingSize);

void ImpedanceCore::on_frame(const FrameSample& frame) noexcept {
  ++counters_.frames;
  ever_frame_ = true;
  last_frame_arrival_ns_ = std::max(last_frame_arrival_ns_, frame.arrival_ns);
  if (accept_any_seq_) {
    // Frames are back after a sensor timeout: a new sequence (exo_can_io may have restarted).
    accept_any_seq_ = false;
    if (have_sent_ && frame.seq <= last_sent_) ++counters_.seq_restarts;
    clear_sequence();
    state_ = CoreState::kWaiting;
  } else if (have_frame_ && is_seq_restart(frame.seq, newest_frame_seq_)) {
    ++counters_.seq_restarts;
    clear_sequence();
  }
  if (have_sent_ && frame.seq <= last_sent_) {
    ++counters_.frames_after_command;
    return;
  }
  FrameSlot& slot = frames_[slot_of(frame.seq)];
  if (slot.valid && slot.sample.seq > frame.seq) return;  // a newer frame holds the slot
  slot.valid = true;
  slot.sample = frame;
  if (!have_frame_ || frame.seq > newest_frame_seq_) newest_frame_seq_ = frame.seq;
  have_frame_ = true;
}

void ImpedanceCore::on_trajectory(const TrajectorySample& trajectory) noexcept {
  ++counters_.trajectories;
  // In flight from before a restart of the sequence, or otherwise far ahead of every frame.
  if (have_frame_ && trajectory.seq > newest_frame_seq_ + kRingSize) {
    ++counters_.trajectories_unused;
    return;
  }
  if (have_sent_ && trajectory.seq <= last_sent_) ++counters_.trajectories_after_command;
  TrajectorySlot& slot = trajectories_[slot_of(trajectory.seq)];
  if (slot.valid && slot.sample.seq > trajectory.seq) return;  // keep the newer one
  slot.valid = true;
  slot.unusable = false;
  slot.sample = trajectory;
  if (!have_trajectory_ || trajectory.seq > newest_trajectory_seq_) {
    newest_trajectory_seq_ = trajectory.seq;
  }
  have_trajectory_ = true;
}

const ImpedanceCore::TrajectorySlot* ImpedanceCore::find_trajectory(
    std::uint64_t seq) const noexcept {
  const TrajectorySlot& slot = trajectories_[slot_of(seq)];
  return slot.valid && slot.sample.seq == seq ? &slot : nullptr;
}

const ImpedanceCore::FrameSlot* ImpedanceCore::first_pending_frame() const noexcept {
  if (!have_frame_) return nullptr;
  const std::uint64_t ring_low =
      newest_frame_seq_ + 1 >= kRingSize ? newest_frame_seq_ + 1 - kRingSize : 0;
  std::uint64_t s = have_sent_ ? std::max(last_sent_ + 1, ring_low) : ring_low;
  for (; s <= newest_frame_seq_; ++s) {
    const FrameSlot& slot = frames_[slot_of(s)];
    if (slot.valid && slot.sample.seq == s) return &slot;
  }
  return nullptr;
}

const ImpedanceCore::TrajectorySlot* ImpedanceCore::orphan_trajectory() const noexcept {
  if (!have_trajectory_ || !have_measured_) return nullptr;
  const std::uint64_t t = newest_trajectory_seq_;
  if (have_sent_ && t <= last_sent_) return nullptr;
  if (have_frame_ && t <= newest_frame_seq_) return nullptr;  // its frame is here or lost
  const TrajectorySlot* slot = find_trajectory(t);
  return slot != nullptr && !slot->unusable ? slot : nullptr;
}

double ImpedanceCore::dt_s(std::int64_t stamp_ns) const noexcept {
  if (!have_measured_) return config_.control.nominal_period_s;
  const double dt = static_cast<double>(stamp_ns - measured_stamp_ns_) * 1e-9;
  return dt > 0.0 ? dt : config_.control.nominal_period_s;
}

void ImpedanceCore::command(std::uint64_t seq, std::int64_t stamp_ns,
                            const control::MeasuredState& measured,
                            const TrajectorySample* reference, Basis basis) noexcept {
  if (out_count_ >= out_.size()) return;  // cannot happen: at most kRingSize frames + 1
  const double dt = dt_s(stamp_ns);
  const control::ControlCommand* cmd = nullptr;
  switch (basis) {
    case Basis::kHold:
      controller_.request_mode(control::ControlMode::kHold);
      cmd = &controller_.update(measured, dt);
      break;
    case Basis::kSac:
      controller_.request_mode(control::ControlMode::kSac);
      cmd = &controller_.update(measured, dt);
      break;
    case Basis::kMatched:
    case Basis::kTrajectoryReused:
    case Basis::kFrameReused:
      controller_.request_mode(config_.control.controller);
      cmd = &controller_.update(measured, reference->reference, dt);
      break;
  }
  Command& out = out_[out_count_++];
  out.seq = seq;
  out.stamp_ns = stamp_ns;
  out.torque_nm = cmd->torque_nm;
  out.mode = cmd->mode;
  out.basis = basis;

  have_sent_ = true;
  last_sent_ = seq;
  if (basis != Basis::kFrameReused) measured_seq_ = seq;
  measured_stamp_ns_ = stamp_ns;
  measured_ = measured;
  have_measured_ = true;

  ++counters_.commands;
  const CoreState before = state_;
  switch (basis) {
    case Basis::kMatched:
      ++counters_.matched;
      state_ = CoreState::kTracking;
      break;
    case Basis::kSac:
      state_ = CoreState::kTracking;
      break;
    case Basis::kTrajectoryReused:
      ++counters_.trajectory_reused;
      state_ = CoreState::kBridging;
      break;
    case Basis::kFrameReused:
      ++counters_.frame_reused;
      state_ = CoreState::kBridging;
      break;
    case Basis::kHold:
      ++counters_.hold;
      if (before != CoreState::kHold) ++counters_.hold_entries;
      state_ = CoreState::kHold;
      break;
  }
}

std::span<const Command> ImpedanceCore::step(std::int64_t now_ns) noexcept {
  out_count_ = 0;
  if (ever_frame_ && state_ != CoreState::kSensorTimeout &&
      now_ns - last_frame_arrival_ns_ >= config_.sensor_timeout_ns) {
    enter_sensor_timeout();
  }
  if (state_ == CoreState::kSensorTimeout) return {};

  const bool sac = config_.control.controller == control::ControlMode::kSac;
  bool waiting = false;
  while (const FrameSlot* pending = first_pending_frame()) {
    FrameSlot& slot = frames_[slot_of(pending->sample.seq)];
    const FrameSample& f = slot.sample;
    if (sac) {
      command(f.seq, f.stamp_ns, f.measured, nullptr, Basis::kSac);
    } else if (const TrajectorySlot* t = find_trajectory(f.seq)) {
      command(f.seq, f.stamp_ns, f.measured, &t->sample, Basis::kMatched);
    } else {
      const TrajectorySlot* newest =
          have_trajectory_ ? find_trajectory(newest_trajectory_seq_) : nullptr;
      const bool usable = newest != nullptr &&
                          (newest_trajectory_seq_ >= f.seq ||
                           f.seq - newest_trajectory_seq_ <= config_.max_trajectory_age_cycles);
      const bool expired = now_ns - f.arrival_ns >= config_.trajectory_wait_ns;
      // One writer delivers in order: once a newer trajectory is here, this one is lost.
      const bool superseded = have_trajectory_ && newest_trajectory_seq_ > f.seq;
      // Waiting only makes sense while trajectories flow: with none within the age limit the
      // frame goes to the hold at once, without the wait's latency.
      if (usable && !expired && !superseded) {
        waiting = true;
        break;
      }
      ++counters_.trajectory_late;
      if (usable) {
        command(f.seq, f.stamp_ns, f.measured, &newest->sample, Basis::kTrajectoryReused);
      } else {
        command(f.seq, f.stamp_ns, f.measured, nullptr, Basis::kHold);
      }
    }
    slot.valid = false;
  }

  if (!sac && !waiting) {
    if (const TrajectorySlot* orphan = orphan_trajectory()) {
      const TrajectorySample& t = orphan->sample;
      if (now_ns - t.arrival_ns >= config_.frame_wait_ns) {
        if (t.seq - measured_seq_ <= config_.max_frame_age_cycles) {
          command(t.seq, t.stamp_ns, measured_, &t, Basis::kFrameReused);
        } else {
          ++counters_.trajectories_unused;
          trajectories_[slot_of(t.seq)].unusable = true;
        }
      }
    }
  }
  return {out_.data(), out_count_};
}

std::int64_t ImpedanceCore::next_deadline_ns() const noexcept {
  std::int64_t deadline = -1;
  auto consider = [&deadline](std::int64_t t) {
    if (deadline < 0 || t < deadline) deadline = t;
  };
  if (ever_frame_ && state_ != CoreState::kSensorTimeout) {
    consider(last_frame_arrival_ns_ + config_.sensor_timeout_ns);
  }
  if (config_.control.controller == control::ControlMode::kSac) return deadline;
  if (const FrameSlot* pending = first_pending_frame()) {
    consider(pending->sample.arrival_ns + config_.trajectory_wait_ns);
  } else if (const TrajectorySlot* orphan = orphan_trajectory()) {
    consider(orphan->sample.arrival_ns + config_.frame_wait_ns);
  }
  return deadline;
}

}  // namespace exo::impedance
