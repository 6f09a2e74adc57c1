#include "can_io_service.hpp"

#include "can/bus_load.hpp"
#include "rt/clock.hpp"

#ifndef EXO_SOURCE_DIR
#define EXO_SOURCE_DIR "."
#endif

namespace exo::can_io {

namespace {
// Real-time log event codes.
enum Event : std::uint16_t {
  kEvState = 1,
  kEvSafe,
  kEvRearm,
  kEvIncomplete,
  kEvNodeMissing,
  kEvEmcy,
  kEvOperatorRequest,
  kEvCommandRefused,
};
}  // namespace

const char* to_string(IoState s) {
  switch (s) {
    case IoState::kInit:
      return "init";
    case IoState::kPreOperational:
      return "pre_operational";
    case IoState::kOperational:
      return "operational";
    case IoState::kSafe:
      return "safe";
    case IoState::kFault:
      return "fault";
  }
  return "?";
}

CanIoConfig CanIoConfig::from_config(const config::Node& root) {
  CanIoConfig c;
  const std::optional<config::Node> node = root.child_if("can_io");
  const config::Node n = node ? *node : config::Document::empty().root();
  c.frame_map_path = n.has("frame_map")
                         ? config::resolve_path(n, n.get<std::string>("frame_map"))
                         : std::string(EXO_SOURCE_DIR) + "/deploy/config/frame_map.yaml";
  c.frame_map = can::FrameMap::load_file(c.frame_map_path);
  const can::TimingReport timing = can::analyse_timing(c.frame_map);
  if (auto ok = can::check_timing(timing); !ok) {
    throw config::ConfigError(root.file(),
                              n.path().empty() ? "can_io.frame_map" : n.path() + ".frame_map",
                              c.frame_map_path + ": " + ok.error());
  }
  c.buses = io::BusSetConfig::from_config(n.child_if("buses"), c.frame_map, can::MapRole::kMaster);
  if (auto m = n.child_if("master")) c.master = io::MasterConfig::from_config(*m);
  JointVector rated = JointVector::Constant(1e9);
  for (const can::DriveSpec& d : c.frame_map.drives()) {
    rated[static_cast<int>(d.joint)] = d.rated_torque_nm;
  }
  c.safety = io::SafetyConfig::from_config(
      n.child_if("safety") ? *n.child_if("safety") : config::Document::empty().root(), rated);
  const double period_us = 1e6 / c.frame_map.timing().cycle_rate_hz;
  c.tpdo_window_us = n.get_or_in<std::int64_t>("tpdo_window_us", c.tpdo_window_us, 50,
                                               static_cast<std::int64_t>(period_us * 0.9));
  c.fault_reset_on_request = n.get_or("fault_reset_on_request", c.fault_reset_on_request);
  return c;
}

void CanIoService::load_config(const config::Node& root,
                               const std::map<std::string, std::string>&) {
  config_ = CanIoConfig::from_config(root);
}

void CanIoService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  rt_log_ = ctx.rt_log;
  operator_requests_ = ctx.operator_requests;

  const can::TimingReport timing = can::analyse_timing(config_.frame_map);
  logger_->info("event=frame_map path={} rate_hz={} load_ok={} timing_ok={}",
                config_.frame_map_path, timing.cycle_rate_hz, timing.load_ok, timing.timing_ok);
  for (const auto& b : timing.buses) {
    logger_->info(
        "event=bus_load bus={} bitrate_bps={} load_percent={:.1f} worst_cycle_in_us={:.1f} "
        "worst_cycle_out_us={:.1f}",
        b.name, b.bitrate_bps, b.load_percent, b.input_us, b.output_us);
  }
  logger_->info(
      "event=cycle_timing period_us={:.1f} input_us={:.1f} software_budget_us={:.1f} "
      "output_us={:.1f} software_available_us={:.1f} budget_left_us={:.1f}",
      timing.period_us, timing.input_us, timing.software_budget_us, timing.output_us,
      timing.software_available_us, timing.budget_left_us);
  // The same figures as a table for a human reading the log.
  std::string table = can::format_timing(timing);
  std::size_t start = 0;
  while (start < table.size()) {
    const std::size_t nl = table.find('\n', start);
    const std::string line =
        table.substr(start, nl == std::string::npos ? std::string::npos : nl - start);
    if (!line.empty()) logger_->info("timing | {}", line);
    if (nl == std::string::npos) break;
    start = nl + 1;
  }

  buses_ = io::open_buses(config_.buses, config_.frame_map);
  for (const auto& b : buses_) logger_->info("event=bus_open bus={}", b->name());
  master_ = std::make_unique<io::CanMaster>(config_.frame_map, config_.master, io::raw(buses_));
  gate_ = std::make_unique<io::SafetyGate>(config_.safety);

  frame_writer_ = std::make_unique<dds::RtWriter<exo::SensorFramePubSubType>>(
      *ctx.participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, *ctx.publisher);
  command_latency_ = std::make_unique<rt::LatencyHistogram>();
  command_reader_ = std::make_unique<dds::RtReader<exo::JointCommandPubSubType>>(
      *ctx.participant, dds::topics::kJointCommand, dds::TopicClass::kRealTime, ctx.wakeup);
  status_->watch(frame_writer_->counters());
  status_->watch(command_reader_->counters());

  counters_.frames_in = &status_->counter("frames_in");
  counters_.frames_out = &status_->counter("frames_out");
  counters_.decode_errors = &status_->counter("decode_errors");
  counters_.incomplete_cycles = &status_->counter("incomplete_cycles");
  counters_.stale_commands = &status_->counter("stale_commands");
  counters_.late_commands = &status_->counter("late_commands");
  counters_.invalid_commands = &status_->counter("invalid_commands");
  counters_.torque_clamped = &status_->counter("torque_clamped");
  counters_.limit_blocked = &status_->counter("soft_limit_blocked");
  counters_.safe_entries = &status_->counter("safe_entries");
  counters_.rearms = &status_->counter("rearms");
  counters_.bus_errors = &status_->counter("bus_errors");
  counters_.emcy = &status_->counter("emcy");
  counters_.nodes_missing = &status_->counter("nodes_missing");
  counters_.send_failures = &status_->counter("send_failures");
  // The frame seq of the newest JointCommand received: after the controller dies, the SYNC
  // its watchdog is counted from.
  counters_.newest_command_seq = &status_->counter("newest_command_seq");
  counters_.old_commands = &status_->counter("old_commands");
  counters_.future_commands = &status_->counter("future_commands");

  rt_log_->define(kEvState, spdlog::level::info, "event=state state={i0} seq={i1}");
  rt_log_->define(kEvSafe, spdlog::level::warn, "event=safe_state reason={i0} seq={i1}");
  rt_log_->define(kEvRearm, spdlog::level::info, "event=rearmed seq={i1}");
  rt_log_->define(kEvIncomplete, spdlog::level::warn,
                  "event=tpdos_incomplete seq={i0} arrived_mask={i1}");
  rt_log_->define(kEvNodeMissing, spdlog::level::err, "event=node_missing node={i0} seq={i1}");
  rt_log_->define(kEvEmcy, spdlog::level::err, "event=emcy node={i0} code={i1}");
  rt_log_->define(kEvOperatorRequest, spdlog::level::warn,
                  "event=operator_request action=fault_reset_and_rearm seq={i1}");
  rt_log_->define(kEvCommandRefused, spdlog::level::warn,
                  "event=command_refused reason=\"seq repeated, going back or ahead of the "
                  "frames sent\" seq={i0} newest_seq={i1}");
  status_->set_message("pre-operational: starting nodes");
}

service::LoopSpec CanIoService::loop_spec() const {
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kPeriodic;
  spec.period_ns = static_cast<std::int64_t>(1e9 / config_.frame_map.timing().cycle_rate_hz);
  spec.budget_ns = spec.period_ns;
  return spec;
}

void CanIoService::activate() { master_->set_drive_goal(can::Cia402Goal::kOperationEnabled); }

void CanIoService::set_state(IoState s, std::int64_t now_ns) noexcept {
  if (s == state_) return;
  state_ = s;
  rt_log_->record(kEvState, now_ns, static_cast<std::int64_t>(s),
                  static_cast<std::int64_t>(master_->seq()));
  switch (s) {
    case IoState::kInit:
      status_->set_state(service::State::kInit);
      break;
    case IoState::kPreOperational:
      status_->set_state(service::State::kConfigured);
      break;
    case IoState::kOperational:
      status_->set_state(service::State::kActive);
      break;
    case IoState::kSafe:
      status_->set_state(service::State::kSafe);
      break;
    case IoState::kFault:
      status_->set_state(service::State::kFault);
      break;
  }
}

std::int64_t CanIoService::update(std::int64_t now_ns) noexcept {
  if (!started_) {
    master_->start(now_ns);
    started_ = true;
    set_state(IoState::kPreOperational, now_ns);
  }
  // Operator request (SIGUSR2): fault reset of the drives, and re-arm of the gate.
  if (operator_requests_ != nullptr) {
    const std::uint64_t r = operator_requests_->load(std::memory_order_relaxed);
    if (r != operator_requests_seen_) {
      operator_requests_seen_ = r;
      if (config_.fault_reset_on_request) master_->request_fault_reset();
      gate_->request_rearm();
      rt_log_->record(kEvOperatorRequest, now_ns, 0, static_cast<std::int64_t>(master_->seq()));
    }
  }
  // The newest JointCommand; older ones queued behind it are superseded. A command must name
  // a frame already sent and newer than that of the command in hand: a repeated or older seq
  // would replace a good command by a stale one (and a far older one trip the watchdog), a seq
  // ahead of the frames sent cannot come from a controller and would lock out the good ones.
  while (command_reader_->take(command_)) {
    const std::uint64_t seq = command_.seq();
    const bool old = have_command_ && seq <= newest_.seq;
    if (old || seq > master_->seq()) {
      if (old) {
        ++old_commands_;
      } else {
        ++future_commands_;
      }
      command_reader_->note_invalid();
      rt_log_->record(kEvCommandRefused, now_ns, static_cast<std::int64_t>(seq),
                      have_command_ ? static_cast<std::int64_t>(newest_.seq) : -1);
      continue;
    }
    command_latency_->record(command_reader_->last_info().received_ns - command_.source_stamp_ns());
    newest_.seq = seq;
    for (std::size_t j = 0; j < kJoints; ++j) {
      newest_.torque_nm[static_cast<int>(j)] = command_.torque_nm()[j];
    }
    if (!newest_.torque_nm.allFinite()) command_reader_->note_invalid();  // the gate goes safe
    have_command_ = true;
  }

  const bool faulted = master_->faulted();
  const bool enabled = master_->drives_enabled();
  if (faulted || !enabled) gate_->enter_safe(io::SafeReason::kRequested);
  const bool was_safe = gate_->safe();
  const std::uint64_t cycle = master_->seq() + 1;  // the SYNC about to go out
  JointVector torque = gate_->apply(cycle, have_command_ ? &newest_ : nullptr, master_->position(),
                                    master_->velocity());
  // A faulted or disabled drive gets no torque at all (damping needs a working drive).
  if (faulted || !enabled) torque.setZero();
  if (gate_->safe() && !was_safe) {
    rt_log_->record(kEvSafe, now_ns, static_cast<std::int64_t>(gate_->reason()),
                    static_cast<std::int64_t>(cycle));
  }
  if (!gate_->safe() && was_safe)
    rt_log_->record(kEvRearm, now_ns, 0, static_cast<std::int64_t>(cycle));
  last_torque_ = torque;

  const std::uint64_t seq = master_->send_commands_and_sync(torque, now_ns);
  const bool complete = master_->collect(now_ns + config_.tpdo_window_us * rt::kNsPerUs);
  const can::ProcessImage& img = master_->image();
  if (!complete)
    rt_log_->record(kEvIncomplete, now_ns, static_cast<std::int64_t>(seq), img.feedback_mask);

  frame_.seq(seq);
  frame_.source_stamp_ns(master_->sync_stamp_ns());
  const JointVector& qd = master_->velocity();
  for (std::size_t j = 0; j < kJoints; ++j) {
    frame_.q_rad()[j] = img.position_rad[j];
    frame_.qd_rad_s()[j] = qd[static_cast<int>(j)];
    frame_.torque_measured_nm()[j] = img.torque_nm[j];
    frame_.cuff_force_n()[j] = img.cuff_force_n[j];
    frame_.statusword()[j] = img.statusword[j];
  }
  for (std::size_t l = 0; l < kLegs; ++l) {
    frame_.heel_contact()[l] = img.heel_contact[l];
    frame_.toe_contact()[l] = img.toe_contact[l];
    frame_.incline_rad()[l] = img.incline_rad[l];
  }
  frame_.arrived_mask(img.feedback_mask);
  (void)frame_writer_->publish(frame_);

  if (faulted) {
    set_state(IoState::kFault, now_ns);
  } else if (!enabled) {
    set_state(IoState::kPreOperational, now_ns);
  } else if (gate_->safe()) {
    set_state(IoState::kSafe, now_ns);
  } else {
    set_state(IoState::kOperational, now_ns);
  }
  publish_counters();
  return master_->sync_stamp_ns();
}

void CanIoService::publish_counters() noexcept {
  const io::MasterCounters& m = master_->counters();
  const io::SafetyCounters& g = gate_->counters();
  counters_.frames_in->store(m.frames_in, std::memory_order_relaxed);
  counters_.frames_out->store(m.frames_out, std::memory_order_relaxed);
  counters_.decode_errors->store(m.decode_errors, std::memory_order_relaxed);
  counters_.incomplete_cycles->store(m.incomplete_cycles, std::memory_order_relaxed);
  counters_.stale_commands->store(g.stale, std::memory_order_relaxed);
  counters_.late_commands->store(g.late, std::memory_order_relaxed);
  counters_.invalid_commands->store(g.non_finite, std::memory_order_relaxed);
  counters_.torque_clamped->store(g.clamped, std::memory_order_relaxed);
  counters_.limit_blocked->store(g.limit_blocked, std::memory_order_relaxed);
  counters_.safe_entries->store(g.safe_entries, std::memory_order_relaxed);
  counters_.rearms->store(g.rearms, std::memory_order_relaxed);
  counters_.send_failures->store(m.send_failures, std::memory_order_relaxed);
  counters_.emcy->store(m.emcy, std::memory_order_relaxed);
  if (have_command_) counters_.newest_command_seq->store(newest_.seq, std::memory_order_relaxed);
  counters_.old_commands->store(old_commands_, std::memory_order_relaxed);
  counters_.future_commands->store(future_commands_, std::memory_order_relaxed);
  std::uint64_t bus_errors = 0;
  for (const auto& b : buses_) {
    const can::BusCounters c = b->counters();
    bus_errors += c.error_frames + c.bus_off + c.rx_overruns + c.down;
  }
  counters_.bus_errors->store(bus_errors, std::memory_order_relaxed);
  std::uint64_t missing = 0;
  for (const io::NodeHealth& n : master_->nodes()) missing += n.missing ? 1 : 0;
  counters_.nodes_missing->store(missing, std::memory_order_relaxed);
}

void CanIoService::report() {
  // Status thread: a human-readable note of what holds the machine.
  std::string note = std::string("state=") + to_string(state_);
  for (const io::NodeHealth& n : master_->nodes()) {
    if (n.missing) note += " node " + std::to_string(n.node) + " missing;";
    if (n.emcy_code != 0) {
      char code[16];
      std::snprintf(code, sizeof code, "0x%04X", n.emcy_code);
      note += " node " + std::to_string(n.node) + " EMCY " + code + ";";
    }
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    const can::Cia402State s = master_->drive_state(j);
    if (s != can::Cia402State::kOperationEnabled) {
      note += " " + std::string(kJointNames[j]) + " " + can::to_string(s) + ";";
    }
  }
  if (gate_->safe()) note += std::string(" safe: ") + io::to_string(gate_->reason());
  status_->set_message(note);
}

void CanIoService::shutdown() noexcept {
  if (command_latency_ && command_latency_->count() > 0 && logger_) {
    // The real-time thread has stopped: the histogram is ours to read.
    const rt::LatencyHistogram& h = *command_latency_;
    logger_->info(
        "event=command_latency count={} p50_us={:.1f} p99_us={:.1f} p999_us={:.1f} max_us={:.1f} "
        "what=\"SensorFrame source stamp (SYNC) to JointCommand arrival in exo_can_io\"",
        h.count(), static_cast<double>(h.quantile_ns(0.5)) / 1e3,
        static_cast<double>(h.quantile_ns(0.99)) / 1e3,
        static_cast<double>(h.quantile_ns(0.999)) / 1e3, static_cast<double>(h.max_ns()) / 1e3);
  }
  if (master_) {
    // Leave the drives without torque: a zero-torque RPDO + SYNC, then disable operation.
    master_->set_drive_goal(can::Cia402Goal::kSwitchedOn);
    const JointVector zero = JointVector::Zero();
    (void)master_->send_commands_and_sync(zero, rt::now_ns());
    if (logger_) logger_->info("event=shutdown torque=zero drives=switched_on");
  }
  command_reader_.reset();
  frame_writer_.reset();
  master_.reset();
  for (auto& b : buses_) b->close();
  buses_.clear();
}

}  // namespace exo::can_io
