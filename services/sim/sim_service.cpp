#include "sim_service.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include "rt/clock.hpp"

#ifndef EXO_SOURCE_DIR
#define EXO_SOURCE_DIR "."
#endif

namespace exo::sim_service {

namespace {
enum Event : std::uint16_t { kEvFault = 1, kEvBoot };
// Longest wait for a frame: faults, heartbeats and the drives' state machines run at this
// resolution; the physics and the ground-truth rows do not depend on it.
constexpr std::int64_t kMaxWaitNs = 1'000'000;
constexpr std::int64_t kMaxRowsCaughtUp = 50;  // ground-truth rows written after a stall
// Random streams of the bus faults: this + bus index (the simulator uses 0..2).
constexpr std::uint64_t kBusFaultStream = 100;
}  // namespace

SimServiceConfig SimServiceConfig::from_config(const config::Node& root,
                                               const std::map<std::string, std::string>& options) {
  SimServiceConfig c;
  const std::optional<config::Node> node = root.child_if("sim");
  const config::Node n = node ? *node : config::Document::empty().root();
  c.physics_path = n.has("physics_file")
                       ? config::resolve_path(n, n.get<std::string>("physics_file"))
                       : std::string(EXO_SOURCE_DIR) + "/deploy/config/sim_physics.yaml";
  {
    config::Document physics = config::Document::load_file(c.physics_path);
    c.physics = sim::SimConfig::from_config(physics.root());
    physics.finish();
  }
  // Cadence changes given here replace the physics file's (gait.cadence_changes).
  if (n.has("cadence_changes")) {
    c.physics.cadence_changes = sim::CadenceChange::list_from_config(n, "cadence_changes");
  }
  // A gait profile given here (or on the command line) replaces the physics file's.
  std::string profile;
  if (n.has("profile")) profile = config::resolve_path(n, n.get<std::string>("profile"));
  if (auto it = options.find("profile"); it != options.end()) profile = it->second;
  if (!profile.empty()) {
    try {
      c.physics.profile = sim::GaitProfile::load(profile);
      c.physics.profile_path = profile;
    } catch (const config::ConfigError&) {
      throw;
    } catch (const std::exception& e) {
      throw config::ConfigError(root.file(), "sim.profile", e.what());
    }
  }
  try {
    c.physics.validate();
  } catch (const std::exception& e) {
    throw config::ConfigError(c.physics_path, "<physics>", e.what());
  }
  c.frame_map_path = n.has("frame_map")
                         ? config::resolve_path(n, n.get<std::string>("frame_map"))
                         : std::string(EXO_SOURCE_DIR) + "/deploy/config/frame_map.yaml";
  c.frame_map = can::FrameMap::load_file(c.frame_map_path);
  c.buses = io::BusSetConfig::from_config(n.child_if("buses"), c.frame_map, can::MapRole::kDevices);
  c.ground_truth_csv = n.get_or<std::string>("ground_truth_csv", "");
  if (auto it = options.find("ground-truth"); it != options.end()) c.ground_truth_csv = it->second;
  c.ground_truth_rate_hz = n.get_or_in("ground_truth_rate_hz", c.ground_truth_rate_hz, 1.0, 5000.0);
  c.drive_rpdo_timeout_ms =
      n.get_or_in("drive_rpdo_timeout_ms", c.drive_rpdo_timeout_ms, 0.0, 1000.0);
  std::vector<std::string> bus_names;
  for (const can::BusSpec& b : c.frame_map.buses()) bus_names.push_back(b.name);
  c.faults = faults_from_config(n, bus_names);
  if (auto it = options.find("fault"); it != options.end()) {
    std::vector<FaultEvent> more = faults_from_text(it->second, bus_names);
    c.faults.insert(c.faults.end(), more.begin(), more.end());
    std::stable_sort(c.faults.begin(), c.faults.end(),
                     [](const FaultEvent& a, const FaultEvent& b) { return a.at_ns < b.at_ns; });
  }
  return c;
}

void SimService::load_config(const config::Node& root,
                             const std::map<std::string, std::string>& options) {
  config_ = SimServiceConfig::from_config(root, options);
}

void SimService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  rt_log_ = ctx.rt_log;
  sim_ = std::make_unique<sim::Simulator>(config_.physics);
  buses_ = io::open_buses(config_.buses, config_.frame_map);
  // Every bus behind the decorator of the bus faults (frame_loss, corrupt_burst), each with its
  // own random stream from the physics seed: the nodes never see the difference.
  for (std::size_t b = 0; b < buses_.size(); ++b) {
    auto faulty = std::make_unique<FaultyBus>(
        std::move(buses_[b]), sim::Rng::stream(config_.physics.seed, kBusFaultStream + b).next());
    faulty_.push_back(faulty.get());
    buses_[b] = std::move(faulty);
  }
  devices_ = std::make_unique<io::DeviceEmulator>(config_.frame_map, io::raw(buses_), *sim_);
  devices_->set_rpdo_timeout(static_cast<std::int64_t>(config_.drive_rpdo_timeout_ms * 1e6));
  if (!config_.ground_truth_csv.empty()) {
    const std::filesystem::path parent =
        std::filesystem::path(config_.ground_truth_csv).parent_path();
    std::error_code ec;
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    truth_log_ =
        std::make_unique<sim::GroundTruthLog>(sim::GroundTruthLog::open(config_.ground_truth_csv));
  }
  row_period_ns_ = static_cast<std::int64_t>(1e9 / config_.ground_truth_rate_hz);
  logger_->info(
      "event=sim_configured profile={} physics={} frame_map={} rate_hz={} ground_truth={} "
      "faults={}",
      config_.physics.profile_path, config_.physics_path, config_.frame_map_path,
      config_.physics.rate_hz, config_.ground_truth_csv.empty() ? "off" : config_.ground_truth_csv,
      config_.faults.size());
  for (const FaultEvent& f : config_.faults) {
    logger_->info(
        "event=fault_scheduled kind={} at_s={:.3f} node={} joint={} index={} leg={} bus_mask={} "
        "rate={} duration_s={:.3f} direction={} count={} mode={}",
        to_string(f.kind), rt::ns_to_s(f.at_ns), f.node, f.joint, f.index,
        kLegNames[static_cast<std::size_t>(f.leg)], f.bus_mask, f.rate, rt::ns_to_s(f.duration_ns),
        to_string(f.direction), f.count, to_string(f.corruption));
  }
  for (const sim::CadenceChange& cc : config_.physics.cadence_changes) {
    logger_->info("event=cadence_change_scheduled at_s={:.3f} factor={:.3f}", cc.at_s, cc.factor);
  }
  c_frames_in_ = &status_->counter("frames_in");
  c_frames_out_ = &status_->counter("frames_out");
  c_syncs_ = &status_->counter("syncs");
  c_faults_ = &status_->counter("faults_injected");
  c_truth_rows_dropped_ = &status_->counter("truth_rows_dropped");
  c_send_failures_ = &status_->counter("send_failures");
  c_frames_dropped_ = &status_->counter("frames_dropped");
  c_frames_dropped_in_ = &status_->counter("frames_dropped_in");
  c_frames_corrupted_ = &status_->counter("frames_corrupted");
  c_rpdo_timeouts_ = &status_->counter("drive_rpdo_timeouts");
  rt_log_->define(kEvFault, spdlog::level::warn, "event=fault_injected kind={i0} at_ms={i1}");
  rt_log_->define(kEvBoot, spdlog::level::info, "event=nodes_booted");
}

service::LoopSpec SimService::loop_spec() const {
  // update() waits on the bus itself (the virtual bus blocks on a futex), so the runner's wait
  // returns at once.
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kEvent;
  spec.timeout_ns = 0;
  return spec;
}

void SimService::activate() {
  if (truth_log_) writer_ = std::thread([this] { writer_loop(); });
}

void SimService::writer_loop() {
  sim::GroundTruth row;
  auto last_flush = std::chrono::steady_clock::now();
  bool failed = false;
  while (!writer_stop_.load()) {
    bool any = false;
    while (truth_queue_.pop_into(row)) {
      any = true;
      if (!truth_log_->write(row) && !failed) {
        failed = true;
        logger_->error("event=ground_truth_write_failed path={}", config_.ground_truth_csv);
      }
    }
    // Flush often: tests read the file while the simulator runs.
    if (std::chrono::steady_clock::now() - last_flush > std::chrono::milliseconds(50)) {
      (void)truth_log_->flush();
      last_flush = std::chrono::steady_clock::now();
    }
    if (!any) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  while (truth_queue_.pop_into(row)) (void)truth_log_->write(row);
  (void)truth_log_->flush();
}

void SimService::advance_to(std::int64_t t_ns) noexcept {
  const std::int64_t dt = t_ns - last_step_ns_;
  if (dt <= 0) return;
  sim_->step(rt::ns_to_s(dt));
  last_step_ns_ = t_ns;
}

void SimService::step_to(std::int64_t now_ns) noexcept {
  // Ground-truth rows at their own instants, integrated up to each: the rate of the log does
  // not decide how often this thread wakes. After a stall only the last rows are kept.
  if (truth_log_) {
    if (now_ns - next_row_ns_ > kMaxRowsCaughtUp * row_period_ns_)
      next_row_ns_ = now_ns - kMaxRowsCaughtUp * row_period_ns_;
    while (next_row_ns_ <= now_ns) {
      advance_to(next_row_ns_);
      sim::GroundTruth row = sim_->truth();
      row.mono_ns = next_row_ns_;
      row.sync_count = devices_->counters().actuator_syncs;
      row.sync_counter = devices_->counters().last_actuator_sync_counter;
      row.last_torque_sync = devices_->counters().last_torque_sync;
      if (!truth_queue_.push(row)) {
        truth_dropped_.fetch_add(1, std::memory_order_relaxed);
        c_truth_rows_dropped_->fetch_add(1, std::memory_order_relaxed);
      }
      next_row_ns_ += row_period_ns_;
    }
  }
  advance_to(now_ns);
}

void SimService::apply_faults(std::int64_t now_ns) noexcept {
  while (next_fault_ < config_.faults.size() &&
         now_ns - start_ns_ >= config_.faults[next_fault_].at_ns) {
    const FaultEvent& f = config_.faults[next_fault_++];
    switch (f.kind) {
      case FaultKind::kHeartbeatStop:
        devices_->inject_heartbeat_stop(f.node);
        break;
      case FaultKind::kDriveFault:
        devices_->inject_drive_fault(f.joint, f.code);
        break;
      case FaultKind::kEmcy:
        devices_->inject_emcy(f.node, f.code);
        break;
      case FaultKind::kSensorDropout:
        (void)sim_->set_sensor_valid(f.sensor, f.index, false);
        break;
      case FaultKind::kSensorRestore:
        (void)sim_->set_sensor_valid(f.sensor, f.index, true);
        break;
      case FaultKind::kCuffsDetached:
        sim_->set_cuffs_attached(false);
        break;
      case FaultKind::kCuffsAttached:
        sim_->set_cuffs_attached(true);
        break;
      case FaultKind::kMissedHeelStrike:
        sim_->miss_next_heel_strike(f.leg);
        break;
      case FaultKind::kFrameLoss:
        for (std::size_t b = 0; b < faulty_.size(); ++b) {
          if ((f.bus_mask >> b & 1U) == 0) continue;
          faulty_[b]->set_loss(f.rate, f.direction, f.duration_ns > 0 ? now_ns + f.duration_ns : 0);
        }
        break;
      case FaultKind::kCorruptBurst:
        for (std::size_t b = 0; b < faulty_.size(); ++b) {
          if ((f.bus_mask >> b & 1U) != 0) faulty_[b]->corrupt_next(f.count, f.corruption);
        }
        break;
    }
    c_faults_->fetch_add(1, std::memory_order_relaxed);
    rt_log_->record(kEvFault, now_ns, static_cast<std::int64_t>(f.kind),
                    (now_ns - start_ns_) / rt::kNsPerMs);
  }
}

std::int64_t SimService::update(std::int64_t now_ns) noexcept {
  if (!booted_) {
    start_ns_ = now_ns;
    last_step_ns_ = now_ns;
    next_row_ns_ = now_ns;
    devices_->boot(now_ns);
    booted_ = true;
    rt_log_->record(kEvBoot, now_ns);
  }
  apply_faults(now_ns);
  // Block on the actuator bus (the drives' RPDOs and SYNC) until a frame or kMaxWaitNs.
  const std::int64_t wait = std::max<std::int64_t>(now_ns + kMaxWaitNs - rt::now_ns(), 0);
  auto first = buses_[0]->receive(std::chrono::nanoseconds(wait));
  // Everything that has arrived on either bus is handled in one pass, and the answers (the
  // PDOs each SYNC asks for) reach exo_can_io with one wake-up per bus.
  for (auto& bus : buses_) bus->hold_wakeups();
  if (first) {
    step_to(rt::now_ns());  // the frame acts on the state of this instant
    devices_->on_frame(0, first.value(), rt::now_ns());
  }
  for (bool any = true; any;) {
    any = false;
    for (std::size_t b = 0; b < buses_.size(); ++b) {
      for (auto f = buses_[b]->receive(std::chrono::nanoseconds(0)); f;
           f = buses_[b]->receive(std::chrono::nanoseconds(0))) {
        step_to(rt::now_ns());
        devices_->on_frame(b, f.value(), rt::now_ns());
        any = true;
      }
    }
  }
  for (auto& bus : buses_) bus->release_wakeups();
  const std::int64_t now = rt::now_ns();
  step_to(now);
  devices_->tick(now);
  const io::EmulatorCounters& c = devices_->counters();
  c_frames_in_->store(c.frames_in, std::memory_order_relaxed);
  c_frames_out_->store(c.frames_out, std::memory_order_relaxed);
  c_syncs_->store(c.syncs, std::memory_order_relaxed);
  c_send_failures_->store(c.send_failures, std::memory_order_relaxed);
  std::uint64_t dropped = 0;
  std::uint64_t dropped_in = 0;
  std::uint64_t corrupted = 0;
  for (const FaultyBus* bus : faulty_) {
    dropped += bus->fault_counters().dropped_sent + bus->fault_counters().dropped_received;
    dropped_in += bus->fault_counters().dropped_received;
    corrupted += bus->fault_counters().corrupted;
  }
  c_frames_dropped_->store(dropped, std::memory_order_relaxed);
  c_frames_dropped_in_->store(dropped_in, std::memory_order_relaxed);
  c_frames_corrupted_->store(corrupted, std::memory_order_relaxed);
  c_rpdo_timeouts_->store(c.rpdo_timeouts, std::memory_order_relaxed);
  return now;
}

void SimService::report() {
  const sim::GroundTruth& t = sim_->truth();
  std::string note = "t=" + std::to_string(static_cast<int>(t.time_s)) + "s drives:";
  for (std::size_t j = 0; j < kJoints; ++j) {
    note += std::string(" ") + can::to_string(devices_->drive_state(j));
  }
  status_->set_message(note);
}

void SimService::shutdown() noexcept {
  writer_stop_.store(true);
  if (writer_.joinable()) writer_.join();
  devices_.reset();
  for (auto& b : buses_) b->close();
  faulty_.clear();
  buses_.clear();
  truth_log_.reset();
}

}  // namespace exo::sim_service
