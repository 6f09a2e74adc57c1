#include "impedance_service.hpp"

#include <sys/prctl.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "rt/clock.hpp"

namespace exo::impedance {

// The command's mode is the controller's active mode; both enums count the same way.
static_assert(static_cast<int>(exo::MODE_ZERO_TORQUE) ==
              static_cast<int>(control::ControlMode::kZeroTorque));
static_assert(static_cast<int>(exo::MODE_IMPEDANCE) ==
              static_cast<int>(control::ControlMode::kImpedance));
static_assert(static_cast<int>(exo::MODE_SAC) == static_cast<int>(control::ControlMode::kSac));
static_assert(static_cast<int>(exo::MODE_HOLD) == static_cast<int>(control::ControlMode::kHold));

namespace {

// Real-time log event codes: one per state the core enters.
enum Event : std::uint16_t {
  kEvTracking = 1,
  kEvBridging,
  kEvHold,
  kEvSensorTimeout,
  kEvFramesBack,
};

bool reference_valid(const control::ImpedanceReference& r) noexcept {
  return r.q_d_rad.allFinite() && r.qd_d_rad_s.allFinite() && r.qdd_d_rad_s2.allFinite() &&
         r.kp_nm_rad.allFinite() && r.kd_nms_rad.allFinite() && (r.kp_nm_rad.array() >= 0).all() &&
         (r.kd_nms_rad.array() >= 0).all();
}

service::State service_state(CoreState s) noexcept {
  switch (s) {
    case CoreState::kWaiting:
      return service::State::kConfigured;
    case CoreState::kTracking:
    case CoreState::kBridging:
      return service::State::kActive;
    case CoreState::kHold:
    case CoreState::kSensorTimeout:
      return service::State::kDegraded;
  }
  return service::State::kDegraded;
}

}  // namespace

ImpedanceService::~ImpedanceService() { shutdown(); }

void ImpedanceService::load_config(const config::Node& root,
                                   const std::map<std::string, std::string>&) {
  config_ = ImpedanceConfig::from_config(root);
}

void ImpedanceService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  rt_log_ = ctx.rt_log;
  if (ctx.participant == nullptr) throw std::runtime_error("exo_impedance needs DDS");

  core_ = std::make_unique<ImpedanceCore>(config_);

  timer_fd_ = ::timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (timer_fd_ < 0) throw std::runtime_error(std::string("timerfd: ") + std::strerror(errno));
  // The waits are a few hundred microseconds; the default timer slack of an ordinary thread
  // (50 us) would be a tenth of them. SCHED_FIFO threads have no slack anyway.
  (void)::prctl(PR_SET_TIMERSLACK, 5'000UL, 0UL, 0UL, 0UL);

  frame_reader_ = std::make_unique<dds::RtReader<exo::SensorFramePubSubType>>(
      *ctx.participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, ctx.wakeup);
  trajectory_reader_ = std::make_unique<dds::RtReader<exo::DesiredTrajectoryPubSubType>>(
      *ctx.participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime, ctx.wakeup);
  command_writer_ = std::make_unique<dds::RtWriter<exo::JointCommandPubSubType>>(
      *ctx.participant, dds::topics::kJointCommand, dds::TopicClass::kRealTime, *ctx.publisher);
  status_->watch(frame_reader_->counters());
  status_->watch(trajectory_reader_->counters());
  status_->watch(command_writer_->counters());

  service::StatusBoard& b = *status_;
  counters_.frames = &b.counter("frames");
  counters_.trajectories = &b.counter("trajectories");
  counters_.commands = &b.counter("commands");
  counters_.matched = &b.counter("matched");
  counters_.trajectory_late = &b.counter("trajectory_late");
  counters_.trajectory_reused = &b.counter("trajectory_reused");
  counters_.hold_commands = &b.counter("hold_commands");
  counters_.hold_entries = &b.counter("hold_entries");
  counters_.frame_reused = &b.counter("frame_reused");
  counters_.frames_after_command = &b.counter("frames_after_command");
  counters_.trajectories_after_command = &b.counter("trajectories_after_command");
  counters_.trajectories_unused = &b.counter("trajectories_unused");
  counters_.sensor_timeouts = &b.counter("sensor_timeouts");
  counters_.seq_restarts = &b.counter("seq_restarts");
  counters_.command_queue_drops = &b.counter("command_queue_drops");
  counters_.saturated_cycles = &b.counter("saturated_cycles");
  counters_.rejected_measurements = &b.counter("rejected_measurements");
  counters_.rejected_references = &b.counter("rejected_references");
  counters_.clamped_gains = &b.counter("clamped_gains");
  counters_.non_finite_outputs = &b.counter("non_finite_outputs");
  counters_.mode_switches = &b.counter("mode_switches");
  counters_.trajectory_deadline_misses = &b.counter("trajectory_deadline_misses");
  counters_.frame_deadline_misses = &b.counter("frame_deadline_misses");

  rt_log_->define(kEvTracking, spdlog::level::info, "event=state state=tracking seq={i0}");
  rt_log_->define(kEvBridging, spdlog::level::warn,
                  "event=state state=bridging reason=\"trajectory late: reusing the newest\" "
                  "seq={i0} newest_trajectory_seq={i1}");
  rt_log_->define(kEvHold, spdlog::level::warn,
                  "event=state state=hold reason=\"trajectory late: hold\" seq={i0} "
                  "newest_trajectory_seq={i1}");
  rt_log_->define(kEvSensorTimeout, spdlog::level::warn,
                  "event=state state=sensor_timeout reason=\"SensorFrame stopped: zero torque\" "
                  "last_command_seq={i0}");
  rt_log_->define(kEvFramesBack, spdlog::level::info,
                  "event=sensor_frames_back action=\"ramp in from zero torque\"");

  const control::ControlConfig& c = config_.control;
  logger_->info(
      "event=configured controller={} trajectory_wait_us={} max_trajectory_age_cycles={} "
      "frame_wait_us={} max_frame_age_cycles={} sensor_timeout_ms={} hold_kp_nm_rad={} "
      "switch_rate_nm_s={} torque_limit_nm=[{},{},{},{}]",
      control::to_string(c.controller), config_.trajectory_wait_ns / 1000,
      config_.max_trajectory_age_cycles, config_.frame_wait_ns / 1000, config_.max_frame_age_cycles,
      static_cast<double>(config_.sensor_timeout_ns) / 1e6, c.hold_kp_nm_rad, c.switch_rate_nm_s,
      c.torque_limit_nm(0), c.torque_limit_nm(1), c.torque_limit_nm(2), c.torque_limit_nm(3));
  status_->set_state(service::State::kConfigured);
  status_->set_message("waiting for SensorFrame");
}

service::LoopSpec ImpedanceService::loop_spec() const {
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kEvent;
  spec.timeout_ns = 20'000'000;  // the timerfd carries every deadline; this is a safety net
  spec.period_ns = 1'000'000;    // nominal SensorFrame period, for the jitter statistics
  spec.extra_fds = {timer_fd_};
  return spec;
}

void ImpedanceService::arm_timer(std::int64_t deadline_ns) noexcept {
  if (deadline_ns == armed_ns_) return;
  itimerspec spec{};
  if (deadline_ns >= 0) {
    // An absolute time of zero would disarm the timer.
    const std::int64_t t = deadline_ns > 0 ? deadline_ns : 1;
    spec.it_value.tv_sec = static_cast<time_t>(t / 1'000'000'000);
    spec.it_value.tv_nsec = static_cast<long>(t % 1'000'000'000);
  }
  if (::timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &spec, nullptr) == 0) armed_ns_ = deadline_ns;
}

std::int64_t ImpedanceService::update(std::int64_t) noexcept {
  std::uint64_t expirations = 0;
  (void)!::read(timer_fd_, &expirations, sizeof expirations);  // clears a fired timer
  if (armed_ns_ >= 0 && expirations > 0) armed_ns_ = -1;

  while (frame_reader_->take(frame_)) {
    FrameSample s;
    s.seq = frame_.seq();
    s.stamp_ns = frame_.source_stamp_ns();
    s.arrival_ns = frame_reader_->last_info().received_ns;
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      s.measured.q_rad(i) = frame_.q_rad()[j];
      s.measured.qd_rad_s(i) = frame_.qd_rad_s()[j];
    }
    if (!s.measured.finite()) frame_reader_->note_invalid();  // the controller gives zero torque
    core_->on_frame(s);
  }
  while (trajectory_reader_->take(trajectory_)) {
    TrajectorySample s;
    s.seq = trajectory_.seq();
    s.stamp_ns = trajectory_.source_stamp_ns();
    s.arrival_ns = trajectory_reader_->last_info().received_ns;
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      s.reference.q_d_rad(i) = trajectory_.q_d_rad()[j];
      s.reference.qd_d_rad_s(i) = trajectory_.qd_d_rad_s()[j];
      s.reference.qdd_d_rad_s2(i) = trajectory_.qdd_d_rad_s2()[j];
      s.reference.kp_nm_rad(i) = trajectory_.kp_nm_per_rad()[j];
      s.reference.kd_nms_rad(i) = trajectory_.kd_nm_s_per_rad()[j];
    }
    // The controller falls back to the hold for a cycle with a bad reference.
    if (!reference_valid(s.reference)) trajectory_reader_->note_invalid();
    core_->on_trajectory(s);
  }

  const std::int64_t now = rt::now_ns();  // after taking: the waits are measured from here
  std::int64_t stamp = -1;
  for (const Command& c : core_->step(now)) {
    command_.seq(c.seq);
    command_.source_stamp_ns(c.stamp_ns);
    for (std::size_t j = 0; j < kJoints; ++j) {
      command_.torque_nm()[j] = c.torque_nm(static_cast<Eigen::Index>(j));
    }
    command_.mode(static_cast<exo::ControlMode>(static_cast<std::uint8_t>(c.mode)));
    (void)command_writer_->publish(command_);
    stamp = c.stamp_ns;
  }
  arm_timer(core_->next_deadline_ns());

  const CoreState state = core_->state();
  if (state != last_state_) {
    const auto last_cmd = static_cast<std::int64_t>(core_->last_command_seq());
    const auto newest = static_cast<std::int64_t>(core_->newest_trajectory_seq());
    switch (state) {
      case CoreState::kTracking:
        rt_log_->record(kEvTracking, now, last_cmd);
        break;
      case CoreState::kBridging:
        rt_log_->record(kEvBridging, now, last_cmd, newest);
        break;
      case CoreState::kHold:
        rt_log_->record(kEvHold, now, last_cmd, newest);
        break;
      case CoreState::kSensorTimeout:
        rt_log_->record(kEvSensorTimeout, now, last_cmd);
        break;
      case CoreState::kWaiting:
        if (last_state_ == CoreState::kSensorTimeout) rt_log_->record(kEvFramesBack, now);
        break;
    }
    last_state_ = state;
  }
  status_->set_state(service_state(state));
  core_state_.store(static_cast<std::uint8_t>(state), std::memory_order_relaxed);
  newest_trajectory_seq_.store(core_->newest_trajectory_seq(), std::memory_order_relaxed);
  last_command_seq_.store(core_->last_command_seq(), std::memory_order_relaxed);
  publish_counters();
  return stamp;
}

void ImpedanceService::publish_counters() noexcept {
  const CoreCounters& k = core_->counters();
  const control::ControlCounters c = core_->control_counters();
  constexpr auto r = std::memory_order_relaxed;
  counters_.frames->store(k.frames, r);
  counters_.trajectories->store(k.trajectories, r);
  counters_.commands->store(k.commands, r);
  counters_.matched->store(k.matched, r);
  counters_.trajectory_late->store(k.trajectory_late, r);
  counters_.trajectory_reused->store(k.trajectory_reused, r);
  counters_.hold_commands->store(k.hold, r);
  counters_.hold_entries->store(k.hold_entries, r);
  counters_.frame_reused->store(k.frame_reused, r);
  counters_.frames_after_command->store(k.frames_after_command, r);
  counters_.trajectories_after_command->store(k.trajectories_after_command, r);
  counters_.trajectories_unused->store(k.trajectories_unused, r);
  counters_.sensor_timeouts->store(k.sensor_timeouts, r);
  counters_.seq_restarts->store(k.seq_restarts, r);
  counters_.command_queue_drops->store(command_writer_->queue_drops(), r);
  counters_.saturated_cycles->store(c.saturated_cycles, r);
  counters_.rejected_measurements->store(c.rejected_measurements, r);
  counters_.rejected_references->store(c.rejected_references, r);
  counters_.clamped_gains->store(c.clamped_gains, r);
  counters_.non_finite_outputs->store(c.non_finite_outputs, r);
  counters_.mode_switches->store(c.mode_switches, r);
}

void ImpedanceService::report() {
  const dds::ReaderCounters& t = trajectory_reader_->counters();
  const std::uint64_t traj_misses = t.deadline_missed.load(std::memory_order_relaxed);
  counters_.trajectory_deadline_misses->store(traj_misses, std::memory_order_relaxed);
  counters_.frame_deadline_misses->store(
      frame_reader_->counters().deadline_missed.load(std::memory_order_relaxed),
      std::memory_order_relaxed);

  const auto state = static_cast<CoreState>(core_state_.load(std::memory_order_relaxed));
  const std::uint64_t newest = newest_trajectory_seq_.load(std::memory_order_relaxed);
  const std::uint64_t last = last_command_seq_.load(std::memory_order_relaxed);
  std::string note;
  switch (state) {
    case CoreState::kWaiting:
      note = "waiting for SensorFrame";
      break;
    case CoreState::kTracking:
      note = std::string("tracking: ") +
             std::string(control::to_string(config_.control.controller)) + ", seq " +
             std::to_string(last);
      break;
    case CoreState::kBridging:
      note = "trajectory late: reusing DesiredTrajectory seq " + std::to_string(newest) +
             " for seq " + std::to_string(last);
      break;
    case CoreState::kHold:
      note = "trajectory late: hold (newest DesiredTrajectory seq " + std::to_string(newest) +
             ", command seq " + std::to_string(last) + ")";
      break;
    case CoreState::kSensorTimeout:
      note =
          "SensorFrame stopped: zero torque, no commands (last seq " + std::to_string(last) + ")";
      break;
  }
  note += "; DesiredTrajectory deadline misses " + std::to_string(traj_misses);
  if (t.writers_alive.load(std::memory_order_relaxed) == 0) note += ", no live writer";
  status_->set_message(note);
}

void ImpedanceService::shutdown() noexcept {
  command_writer_.reset();
  trajectory_reader_.reset();
  frame_reader_.reset();
  if (timer_fd_ >= 0) {
    ::close(timer_fd_);
    timer_fd_ = -1;
  }
}

}  // namespace exo::impedance
