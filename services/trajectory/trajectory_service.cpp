#include "trajectory_service.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <span>
#include <vector>

#include "core/seq.hpp"
#include "motion/imitation.hpp"
#include "motion/policy_file.hpp"
#include "rt/rt_settings.hpp"
#include "samples.hpp"
#include "sim/gait_profile.hpp"

namespace exo::trajectory {

namespace {

// Real-time log event codes.
enum Event : std::uint16_t {
  kEvStarted = 1,
  kEvPolicyAppliedRight,  // leg 0
  kEvPolicyAppliedLeft,   // leg 1
  kEvPolicyRefused,
  kEvGaitState,
  kEvCycleDiscarded,
  kEvInputRejected,
};

// Which input kEvInputRejected names.
enum RejectedInput : std::int64_t {
  kRejectedFrame = 0,
  kRejectedIntent = 1,
  kRejectedPhaseInvalid = 2,
  kRejectedPhaseStale = 3,
  kRejectedPhaseAhead = 4,
};

bool finite_frame(const exo::SensorFrame& f) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!std::isfinite(f.q_rad()[j]) || !std::isfinite(f.qd_rad_s()[j]) ||
        !std::isfinite(f.cuff_force_n()[j])) {
      return false;
    }
  }
  return true;
}

bool finite_intent(const exo::IntentEstimate& e) noexcept {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (!std::isfinite(e.q_intent_rad()[j])) return false;
  }
  return true;
}

const char* gait_state_name(motion::GaitState s) {
  switch (s) {
    case motion::GaitState::kStanding:
      return "standing";
    case motion::GaitState::kWalking:
      return "walking";
    case motion::GaitState::kLost:
      return "lost";
  }
  return "?";
}

bool valid_pilot_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (const char c : name) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return name != "." && name != "..";
}

bool same_weights(const motion::Policy& a, const motion::Policy& b) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    const motion::JointPolicy& x = a.joints[j];
    const motion::JointPolicy& y = b.joints[j];
    if (x.goal_rad != y.goal_rad || x.shape_weights.size() != y.shape_weights.size() ||
        x.gain_weights.size() != y.gain_weights.size() || x.shape_weights != y.shape_weights ||
        x.gain_weights != y.gain_weights) {
      return false;
    }
  }
  return true;
}

// Imitation of a gait profile: each leg's joints are at phase 0 at that leg's own heel strike
// (gait::PhaseEstimator's convention, and the simulator's). The profile's samples start at its
// phase 0, which is the heel strike only when `events.heel_strike` is 0: stair descent lands on
// the forefoot and its heel strikes at 8 % of the cycle. So sample i of N lies at gait phase
// 2 pi (i / N - heel_strike) for both legs. (Without the shift the stair-descent start policy ran
// 0.5 rad out of phase: knee tracking error 0.18 rad RMS and 40 N RMS interaction force against
// SAC's 7 N; docs/results.md, Experiment 2.)
motion::ImitationResult imitate_profile(const motion::MotionConfig& config,
                                        const sim::GaitProfile& profile) {
  const std::size_t n = profile.knee_deg.size();
  const double heel_strike = profile.events ? profile.events->heel_strike : 0.0;
  std::array<std::vector<motion::DemoSample>, kJoints> demos;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const bool hip = j == 0 || j == 2;
    demos[j].reserve(n);
    for (std::size_t i = 0; i < n; ++i) {
      double deg = 0.0;
      if (hip) {
        deg = profile.hip_locked_deg ? *profile.hip_locked_deg : profile.hip_deg[i];
      } else {
        deg = profile.knee_deg[i];
      }
      demos[j].push_back(
          {2.0 * M_PI * (static_cast<double>(i) / static_cast<double>(n) - heel_strike),
           deg * M_PI / 180.0});
    }
  }
  const std::array<std::span<const motion::DemoSample>, kJoints> spans{demos[0], demos[1], demos[2],
                                                                       demos[3]};
  return motion::imitate(config, spans);
}

}  // namespace

// ---- configuration and start-up policy ----

TrajectoryConfig TrajectoryConfig::from_config(const config::Node& root,
                                               const std::map<std::string, std::string>& options) {
  TrajectoryConfig c;
  if (auto m = root.child_if("motion")) c.motion = motion::MotionConfig::from_config(*m);
  if (auto t = root.child_if("trajectory")) {
    c.pilot = t->get_or<std::string>("pilot", c.pilot);
    if (!valid_pilot_name(c.pilot)) {
      t->fail("pilot", "'" + c.pilot + "' is not a name of 1-64 characters from [A-Za-z0-9_.-]");
    }
    const std::string dir = t->get_or<std::string>("policy_dir", "");
    if (!dir.empty()) c.policy_dir = config::resolve_path(*t, dir);
    if (auto d = t->child_if("default_policy")) {
      const std::string file = d->get_or<std::string>("file", "");
      if (!file.empty()) c.default_policy_file = config::resolve_path(*d, file);
      const std::string profile = d->get_or<std::string>("profile", "");
      if (!profile.empty()) c.default_profile = config::resolve_path(*d, profile);
    }
  }
  if (auto l = root.child_if("learner_dds")) {
    c.learner_dds = dds::DdsConfig::from_config(*l, "exo_trajectory_learner_link");
  }
  if (auto it = options.find("pilot"); it != options.end()) {
    if (!valid_pilot_name(it->second)) {
      throw config::ConfigError(
          "<command line>", "--pilot",
          "'" + it->second + "' is not a name of 1-64 characters from [A-Za-z0-9_.-]");
    }
    c.pilot = it->second;
  }
  return c;
}

std::string policy_path(const TrajectoryConfig& config) {
  if (config.policy_dir.empty()) return {};
  return config.policy_dir + "/" + config.pilot + ".policy";
}

StartPolicy choose_start_policy(const TrajectoryConfig& config, const std::string& config_file) {
  const motion::PolicyValidator validator(config.motion);
  const std::string file_name = config_file.empty() ? std::string("<defaults>") : config_file;
  StartPolicy start;

  // 1. The pilot's persisted mean policy.
  const std::string path = policy_path(config);
  struct stat st {};
  if (!path.empty() && ::stat(path.c_str(), &st) == 0) {
    motion::LoadedPolicy loaded = motion::load_policy_file(path);
    if (!loaded.ok()) {
      start.refused = loaded.status.message;
    } else if (const motion::PolicyCheck check = validator.check(loaded.policy); !check.ok()) {
      start.refused = path + ": does not fit this configuration: " + motion::to_string(check);
    } else if (loaded.pilot != config.pilot) {
      start.refused =
          path + ": belongs to pilot '" + loaded.pilot + "', not '" + config.pilot + "'";
    } else {
      start.policy = loaded.policy;
      start.source = "file " + path;
      return start;
    }
  }

  // 2. The configured default: a file, the imitation of a profile, or a flat policy.
  if (!config.default_policy_file.empty()) {
    motion::LoadedPolicy loaded = motion::load_policy_file(config.default_policy_file);
    if (!loaded.ok()) {
      throw config::ConfigError(file_name, "trajectory.default_policy.file", loaded.status.message);
    }
    if (const motion::PolicyCheck check = validator.check(loaded.policy); !check.ok()) {
      throw config::ConfigError(
          file_name, "trajectory.default_policy.file",
          config.default_policy_file +
              ": does not fit the motion configuration: " + motion::to_string(check));
    }
    start.policy = loaded.policy;
    start.source = "default file " + config.default_policy_file;
    return start;
  }
  if (!config.default_profile.empty()) {
    sim::GaitProfile profile;
    try {
      profile = sim::GaitProfile::load(config.default_profile);
    } catch (const config::ConfigError& e) {
      // The profile's own error (its file and key) without a second "config error:" prefix.
      throw config::ConfigError(file_name, "trajectory.default_policy.profile",
                                e.file() + ": " + e.key_path() + ": " + e.problem());
    } catch (const std::exception& e) {
      throw config::ConfigError(file_name, "trajectory.default_policy.profile", e.what());
    }
    motion::ImitationResult fit = imitate_profile(config.motion, profile);
    if (!fit.ok()) {
      throw config::ConfigError(file_name, "trajectory.default_policy.profile",
                                config.default_profile + ": imitation failed for joint " +
                                    std::string(kJointNames[fit.joint]) + ": " +
                                    std::string(motion::describe(fit.error)));
    }
    if (const motion::PolicyCheck check = validator.check(fit.policy); !check.ok()) {
      throw config::ConfigError(file_name, "trajectory.default_policy.profile",
                                config.default_profile + ": the imitated policy breaks a bound: " +
                                    motion::to_string(check));
    }
    start.policy = fit.policy;
    start.source = "imitation of " + config.default_profile;
    return start;
  }
  start.policy = motion::flat_policy(config.motion, JointVector::Zero());
  start.source = "flat policy (goal 0, constant K_P)";
  return start;
}

// ---- PolicyInbox ----

PolicyInbox::PolicyInbox(const motion::MotionConfig& config, std::shared_ptr<spdlog::logger> logger)
    : validator_(config),
      logger_(std::move(logger)),
      queue_(std::make_unique<rt::SpscQueue<motion::Policy, kDepth>>()) {}

void PolicyInbox::on_sample(const exo::Policy& sample, const dds::TakeInfo&) noexcept {
  try {
    const std::lock_guard<std::mutex> lock(producer_mutex_);
    received_.fetch_add(1, std::memory_order_relaxed);
    std::string why;
    if (!from_policy_sample(sample, scratch_, &why)) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      logger_->warn("event=policy_rejected policy_id={} rollout_id={} reason=\"{}\"",
                    sample.policy_id(), sample.rollout_id(), why);
      return;
    }
    if (const motion::PolicyCheck check = validator_.check(scratch_); !check.ok()) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
      logger_->warn("event=policy_rejected policy_id={} rollout_id={} reason=\"{}\"",
                    sample.policy_id(), sample.rollout_id(), motion::to_string(check));
      return;
    }
    if (!queue_->push(scratch_)) {
      queue_drops_.fetch_add(1, std::memory_order_relaxed);
      logger_->warn("event=policy_dropped policy_id={} rollout_id={} reason=\"queue full\"",
                    sample.policy_id(), sample.rollout_id());
      return;
    }
    motion::revert_to_mean(scratch_);
    const std::lock_guard<std::mutex> mean_lock(mean_mutex_);
    mean_ = scratch_;
  } catch (const std::exception& e) {
    // Only logging and the optional's copy can throw (allocation); the sample is lost.
    rejected_.fetch_add(1, std::memory_order_relaxed);
  }
}

std::optional<motion::Policy> PolicyInbox::take_mean() {
  const std::lock_guard<std::mutex> lock(mean_mutex_);
  std::optional<motion::Policy> out;
  out.swap(mean_);
  return out;
}

// ---- CycleRecordQueue ----

CycleRecordQueue::CycleRecordQueue(dds::Participant& participant, dds::PublisherThread& publisher)
    : writer_(participant, dds::topics::kCycleRecord, dds::TopicClass::kRecord),
      publisher_(publisher),
      queue_(std::make_unique<rt::SpscQueue<motion::CycleData, kDepth>>()),
      popped_(std::make_unique<motion::CycleData>()) {
  record_.points().reserve(static_cast<std::size_t>(motion::kMaxCyclePoints));
  publisher_.add(this);
}

bool CycleRecordQueue::push(const motion::CycleData& cycle) noexcept {
  if (!queue_->push(cycle)) {
    queue_drops_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }
  publisher_.notify();
  return true;
}

void CycleRecordQueue::drain() noexcept {
  while (queue_->pop_into(*popped_)) {
    try {
      to_cycle_record(*popped_, record_);
    } catch (const std::exception&) {
      queue_drops_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    (void)writer_.write(record_);
  }
}

// ---- TrajectoryService ----

void TrajectoryService::load_config(const config::Node& root,
                                    const std::map<std::string, std::string>& options) {
  config_ = TrajectoryConfig::from_config(root, options);
  config_file_ = root.file();
  try {
    config_.motion.validate();
  } catch (const std::invalid_argument& e) {
    throw config::ConfigError(config_file_.empty() ? "<defaults>" : config_file_, "motion",
                              e.what());
  }
  // Here and not in configure(): a default policy file or profile that cannot be used is a bad
  // configuration, refused (exit 2, one line) before any DDS entity exists.
  start_ = choose_start_policy(config_, config_file_);
}

void TrajectoryService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  rt_log_ = ctx.rt_log;
  if (ctx.participant == nullptr) throw std::runtime_error("exo_trajectory needs DDS");

  const StartPolicy& start = start_;
  if (!start.refused.empty()) {
    logger_->error("event=policy_file_refused reason=\"{}\" using=\"{}\"", start.refused,
                   start.source);
  }
  start_note_ = "start policy: " + start.source +
                (start.refused.empty() ? std::string() : " (persisted file refused)");
  generator_ = std::make_unique<motion::TrajectoryGenerator>(config_.motion, start.policy);
  offered_ = std::make_unique<motion::Policy>();
  for (std::size_t l = 0; l < kLegs; ++l) {
    last_policy_id_[l] = start.policy.policy_id;
    last_rollout_id_[l] = start.policy.rollout_id;
    active_policy_id_[l].store(start.policy.policy_id);
    active_rollout_id_[l].store(start.policy.rollout_id);
  }
  if (start.source.rfind("file ", 0) == 0) last_saved_ = start.policy;

  inbox_ = std::make_unique<PolicyInbox>(config_.motion, logger_);
  frame_reader_ = std::make_unique<dds::RtReader<exo::SensorFramePubSubType>>(
      *ctx.participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, nullptr);
  intent_reader_ = std::make_unique<dds::RtReader<exo::IntentEstimatePubSubType>>(
      *ctx.participant, dds::topics::kIntentEstimate, dds::TopicClass::kRealTime, nullptr);
  phase_reader_ = std::make_unique<dds::RtReader<exo::GaitPhasePubSubType>>(
      *ctx.participant, dds::topics::kGaitPhase, dds::TopicClass::kRealTime, ctx.wakeup);
  desired_writer_ = std::make_unique<dds::RtWriter<exo::DesiredTrajectoryPubSubType>>(
      *ctx.participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime,
      *ctx.publisher);
  {
    // The learner's topics: on their own participant when `learner_dds:` is given. The link is
    // not real-time: that participant's threads run SCHED_OTHER, so whatever happens on the
    // link cannot take a CPU from the loop (docs/architecture.md, "Learner on another host").
    const rt::ScopedSchedOther ordinary_threads;
    if (config_.learner_dds) {
      learner_participant_ = std::make_unique<dds::Participant>(*config_.learner_dds);
      logger_->info("event=learner_link {}", learner_participant_->describe());
    }
    dds::Participant& learner_side =
        learner_participant_ ? *learner_participant_ : *ctx.participant;
    records_ = std::make_unique<CycleRecordQueue>(learner_side, record_publisher_);
    policy_reader_ = std::make_unique<dds::Reader<exo::PolicyPubSubType>>(
        learner_side, dds::topics::kPolicy, dds::TopicClass::kState, ctx.wakeup);
    policy_reader_->set_sink(inbox_.get());
  }

  status_->watch(frame_reader_->counters());
  status_->watch(intent_reader_->counters());
  status_->watch(phase_reader_->counters());
  status_->watch(desired_writer_->counters());
  status_->watch(records_->counters());
  status_->watch(policy_reader_->counters());

  counters_.gait_samples = &status_->counter("gait_samples");
  counters_.desired_published = &status_->counter("desired_published");
  counters_.stale_samples = &status_->counter("stale_samples");
  counters_.seq_restarts = &status_->counter("seq_restarts");
  counters_.invalid_inputs = &status_->counter("invalid_inputs");
  counters_.unmatched_frames = &status_->counter("unmatched_frames");
  counters_.unmatched_intents = &status_->counter("unmatched_intents");
  counters_.gain_clamped = &status_->counter("gain_clamped");
  counters_.dt_clamped = &status_->counter("dt_clamped");
  counters_.policies_received = &status_->counter("policies_received");
  counters_.policies_rejected = &status_->counter("policies_rejected");
  counters_.policies_applied = &status_->counter("policies_applied");
  counters_.policies_superseded = &status_->counter("policies_superseded");
  counters_.rollouts_reverted = &status_->counter("rollouts_reverted");
  counters_.cycles_completed = &status_->counter("cycles_completed");
  counters_.cycles_discarded = &status_->counter("cycles_discarded");
  counters_.record_queue_drops = &status_->counter("record_queue_drops");
  counters_.policy_queue_drops = &status_->counter("policy_queue_drops");
  counters_.policy_saves = &status_->counter("policy_saves");
  counters_.policy_save_failures = &status_->counter("policy_save_failures");
  counters_.learner_record_readers = &status_->counter("learner_record_readers");
  counters_.learner_policy_writers = &status_->counter("learner_policy_writers");
  counters_.rejected_frames = &status_->counter("rejected_frames");
  counters_.rejected_intents = &status_->counter("rejected_intents");
  counters_.phases_ahead = &status_->counter("phases_ahead");

  rt_log_->define(kEvStarted, spdlog::level::info, "event=trajectory_started seq={i0}");
  rt_log_->define(kEvPolicyAppliedRight, spdlog::level::info,
                  "event=policy_applied leg=right policy_id={i0} rollout_id={i1}");
  rt_log_->define(kEvPolicyAppliedLeft, spdlog::level::info,
                  "event=policy_applied leg=left policy_id={i0} rollout_id={i1}");
  rt_log_->define(kEvPolicyRefused, spdlog::level::warn,
                  "event=policy_refused_by_generator policy_id={i0} fault={i1}");
  rt_log_->define(kEvGaitState, spdlog::level::info, "event=gait_state state={i0} seq={i1}");
  rt_log_->define(kEvCycleDiscarded, spdlog::level::info,
                  "event=cycle_discarded leg={i0} outcome={i1}");
  rt_log_->define(kEvInputRejected, spdlog::level::warn,
                  "event=input_rejected input={i0} seq={i1} "
                  "what=\"0 SensorFrame non-finite, 1 IntentEstimate non-finite, 2 GaitPhase "
                  "non-finite (output held), 3 GaitPhase seq repeated or going back, 4 GaitPhase "
                  "seq ahead of every SensorFrame\"");

  logger_->info(
      "event=configured pilot={} policy_file=\"{}\" start_policy=\"{}\" policy_id={} "
      "shape_basis={} gain_basis={} kp_min={} kp_max={} record_points={}",
      config_.pilot, policy_path(config_), start.source, start.policy.policy_id,
      config_.motion.shape_basis.count, config_.motion.gain_basis.count,
      config_.motion.gains.kp_min_nm_per_rad, config_.motion.gains.kp_max_nm_per_rad,
      config_.motion.recorder.points);
  status_->set_state(service::State::kConfigured);
  status_->set_message("waiting for GaitPhase; " + start_note_);
}

void TrajectoryService::activate() {
  // After the runner's main thread has dropped back to SCHED_OTHER: an ordinary thread.
  record_publisher_.start();
}

service::LoopSpec TrajectoryService::loop_spec() const {
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kEvent;
  spec.timeout_ns = 10'000'000;
  spec.period_ns = 1'000'000;  // nominal GaitPhase period, for the jitter statistics
  return spec;
}

// Inputs with non-finite values never enter the rings: the match by seq then falls back to
// the newest good one (counted as unmatched). Real-time path.
void TrajectoryService::take_frames(std::int64_t now_ns) noexcept {
  while (frame_reader_->take(frame_in_)) {
    if (!finite_frame(frame_in_)) {
      counters_.rejected_frames->fetch_add(1, std::memory_order_relaxed);
      frame_reader_->note_invalid();
      rt_log_->record(kEvInputRejected, now_ns, kRejectedFrame,
                      static_cast<std::int64_t>(frame_in_.seq()));
      continue;
    }
    frames_[frame_in_.seq() % kRing] = frame_in_;
    // Far behind the newest (more than the ring): exo_can_io restarted its count.
    if (!have_frame_ || frame_in_.seq() > newest_frame_seq_ ||
        is_seq_restart(frame_in_.seq(), newest_frame_seq_)) {
      newest_frame_seq_ = frame_in_.seq();
    }
    have_frame_ = true;
  }
}

std::int64_t TrajectoryService::update(std::int64_t now_ns) noexcept {
  static_assert(kSeqRestartGap <= kRing, "a restart must be told apart within the rings");
  take_frames(now_ns);
  while (intent_reader_->take(intent_in_)) {
    if (!finite_intent(intent_in_)) {
      counters_.rejected_intents->fetch_add(1, std::memory_order_relaxed);
      intent_reader_->note_invalid();
      rt_log_->record(kEvInputRejected, now_ns, kRejectedIntent,
                      static_cast<std::int64_t>(intent_in_.seq()));
      continue;
    }
    intents_[intent_in_.seq() % kRing] = intent_in_;
    if (!have_intent_ || intent_in_.seq() > newest_intent_seq_ ||
        is_seq_restart(intent_in_.seq(), newest_intent_seq_)) {
      newest_intent_seq_ = intent_in_.seq();
    }
    have_intent_ = true;
  }
  // Policies wait for each leg's next heel strike inside the generator (PolicySwitch).
  while (inbox_->pop_into(*offered_)) {
    const motion::PolicyCheck check = generator_->offer_policy(*offered_);
    if (!check.ok()) {
      // The inbox ran the same validator, so this means a configuration mismatch (a bug).
      ++offered_rejected_;
      rt_log_->record(kEvPolicyRefused, now_ns, offered_->policy_id,
                      static_cast<std::int64_t>(check.fault));
    }
  }
  std::int64_t stamp = -1;
  while (phase_reader_->take(phase_in_)) {
    // Every GaitPhase derives from a SensorFrame this process reads too: one far ahead of the
    // newest frame is not from exo_gait_phase, and taking it would make every later (good)
    // sample look stale to the generator.
    // Frames that arrived since they were taken above come first: a stall of this thread
    // between the two takes (16 ms and more on a loaded CI machine) made a good phase look
    // ahead (a CI run counted 2 where the test sent 1).
    if (have_frame_ && phase_in_.seq() > newest_frame_seq_ + kRing) take_frames(now_ns);
    if (have_frame_ && phase_in_.seq() > newest_frame_seq_ + kRing) {
      counters_.phases_ahead->fetch_add(1, std::memory_order_relaxed);
      phase_reader_->note_invalid();
      rt_log_->record(kEvInputRejected, now_ns, kRejectedPhaseAhead,
                      static_cast<std::int64_t>(phase_in_.seq()));
      continue;
    }
    process(phase_in_, now_ns);
    stamp = phase_in_.source_stamp_ns();
  }
  return stamp;
}

void TrajectoryService::process(const exo::GaitPhase& phase, std::int64_t now_ns) noexcept {
  const std::uint64_t seq = phase.seq();
  motion::MeasuredSample measured;
  const exo::SensorFrame* frame = nullptr;
  if (have_frame_) {
    const exo::SensorFrame& slot = frames_[seq % kRing];
    if (slot.seq() == seq) {
      frame = &slot;
    } else {
      frame = &frames_[newest_frame_seq_ % kRing];
      ++unmatched_frames_;
    }
    for (std::size_t j = 0; j < kJoints; ++j) {
      measured.q_rad[static_cast<int>(j)] = frame->q_rad()[j];
      measured.cuff_force_n[static_cast<int>(j)] = frame->cuff_force_n()[j];
    }
  } else {
    ++unmatched_frames_;
  }
  // The intent of this seq (published right after GaitPhase, so often not here yet): else the
  // newest one; before the first one, the measured angle (exo_gait_phase's own fallback).
  const exo::IntentEstimate* intent = nullptr;
  if (have_intent_) {
    const exo::IntentEstimate& slot = intents_[seq % kRing];
    intent = slot.seq() == seq ? &slot : &intents_[newest_intent_seq_ % kRing];
    if (intent != &slot) ++unmatched_intents_;
  } else {
    ++unmatched_intents_;
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    measured.q_intent_rad[static_cast<int>(j)] =
        intent != nullptr ? intent->q_intent_rad()[j] : measured.q_rad[static_cast<int>(j)];
  }

  if (!started_) {
    JointVector qd = JointVector::Zero();
    if (frame != nullptr) {
      for (std::size_t j = 0; j < kJoints; ++j) qd[static_cast<int>(j)] = frame->qd_rad_s()[j];
    }
    generator_->reset(measured.q_rad, qd);
    started_ = true;
    rt_log_->record(kEvStarted, now_ns, static_cast<std::int64_t>(seq));
  }

  motion::GaitSample gait;
  to_gait_sample(phase, gait);
  const motion::DesiredSample out = generator_->update(gait, measured);
  if (out.status == motion::UpdateStatus::kStale ||
      out.status == motion::UpdateStatus::kInvalidInput) {
    phase_reader_->note_invalid();
    rt_log_->record(
        kEvInputRejected, now_ns,
        out.status == motion::UpdateStatus::kStale ? kRejectedPhaseStale : kRejectedPhaseInvalid,
        static_cast<std::int64_t>(seq));
  }
  if (out.status != motion::UpdateStatus::kStale) {
    to_desired_trajectory(out, desired_);
    (void)desired_writer_->publish(desired_);
    counters_.desired_published->fetch_add(1, std::memory_order_relaxed);
  }
  for (std::size_t l = 0; l < kLegs; ++l) {
    const auto leg = static_cast<Leg>(l);
    if ((out.cycle_complete_mask & (1u << l)) != 0) {
      (void)records_->push(generator_->completed_cycle(leg));
    } else if ((gait.heel_strike_mask & (1u << l)) != 0 &&
               out.status == motion::UpdateStatus::kOk) {
      rt_log_->record(kEvCycleDiscarded, now_ns, static_cast<std::int64_t>(l),
                      static_cast<std::int64_t>(generator_->last_cycle_outcome(leg)));
    }
    if (out.policy_id[l] != last_policy_id_[l] || out.rollout_id[l] != last_rollout_id_[l]) {
      last_policy_id_[l] = out.policy_id[l];
      last_rollout_id_[l] = out.rollout_id[l];
      active_policy_id_[l].store(out.policy_id[l], std::memory_order_relaxed);
      active_rollout_id_[l].store(out.rollout_id[l], std::memory_order_relaxed);
      rt_log_->record(l == 0 ? kEvPolicyAppliedRight : kEvPolicyAppliedLeft, now_ns,
                      out.policy_id[l], out.rollout_id[l]);
    }
  }
  const auto previous = static_cast<motion::GaitState>(gait_state_.load(std::memory_order_relaxed));
  if (gait.state != previous) {
    gait_state_.store(static_cast<std::uint8_t>(gait.state), std::memory_order_relaxed);
    rt_log_->record(kEvGaitState, now_ns, static_cast<std::int64_t>(gait.state),
                    static_cast<std::int64_t>(seq));
  }

  const motion::GeneratorCounters& c = generator_->counters();
  counters_.gait_samples->fetch_add(1, std::memory_order_relaxed);
  counters_.stale_samples->store(c.stale_samples, std::memory_order_relaxed);
  counters_.seq_restarts->store(c.seq_restarts, std::memory_order_relaxed);
  counters_.invalid_inputs->store(c.invalid_inputs, std::memory_order_relaxed);
  counters_.unmatched_frames->store(unmatched_frames_, std::memory_order_relaxed);
  counters_.unmatched_intents->store(unmatched_intents_, std::memory_order_relaxed);
  counters_.gain_clamped->store(c.gain_clamped, std::memory_order_relaxed);
  counters_.dt_clamped->store(c.dt_clamped, std::memory_order_relaxed);
  counters_.policies_applied->store(c.policies_applied, std::memory_order_relaxed);
  counters_.policies_superseded->store(c.policies_superseded, std::memory_order_relaxed);
  counters_.rollouts_reverted->store(c.rollouts_reverted, std::memory_order_relaxed);
  counters_.cycles_completed->store(c.cycles_completed, std::memory_order_relaxed);
  counters_.cycles_discarded->store(c.cycles_discarded, std::memory_order_relaxed);
  status_->set_state(service::State::kActive);
}

void TrajectoryService::persist_mean() {
  std::optional<motion::Policy> mean = inbox_->take_mean();
  const std::string path = policy_path(config_);
  if (!mean || path.empty()) return;
  if (last_saved_ && last_saved_->policy_id == mean->policy_id &&
      same_weights(*last_saved_, *mean)) {
    return;
  }
  ::mkdir(config_.policy_dir.c_str(), 0755);  // one level; an existing directory is fine
  const motion::PolicyFileStatus s = motion::save_policy_file(path, *mean, config_.pilot);
  if (s.ok()) {
    ++saves_;
    last_saved_ = *mean;
    save_note_.clear();
    logger_->info("event=policy_saved path={} policy_id={} update_count={}", path, mean->policy_id,
                  mean->update_count);
  } else {
    ++save_failures_;
    save_note_ = "; saving the policy failed: " + s.message;
    logger_->error("event=policy_save_failed path={} reason=\"{}\"", path, s.message);
  }
  counters_.policy_saves->store(saves_, std::memory_order_relaxed);
  counters_.policy_save_failures->store(save_failures_, std::memory_order_relaxed);
}

void TrajectoryService::report() {
  persist_mean();
  counters_.policies_received->store(inbox_->received(), std::memory_order_relaxed);
  counters_.policies_rejected->store(inbox_->rejected() + offered_rejected_,
                                     std::memory_order_relaxed);
  counters_.policy_queue_drops->store(inbox_->queue_drops(), std::memory_order_relaxed);
  counters_.record_queue_drops->store(records_->queue_drops(), std::memory_order_relaxed);
  // The learner link: whether a learner (on this or another host) is matched. A change is
  // logged, so a person sees the learner's host come and go.
  const std::int32_t readers = records_->counters().readers_matched.load(std::memory_order_relaxed);
  const std::int32_t writers =
      policy_reader_->counters().writers_matched.load(std::memory_order_relaxed);
  counters_.learner_record_readers->store(static_cast<std::uint64_t>(std::max(readers, 0)),
                                          std::memory_order_relaxed);
  counters_.learner_policy_writers->store(static_cast<std::uint64_t>(std::max(writers, 0)),
                                          std::memory_order_relaxed);
  if (readers != reported_record_readers_ || writers != reported_policy_writers_) {
    logger_->info("event=learner_link_matched cycle_record_readers={} policy_writers={}", readers,
                  writers);
    reported_record_readers_ = readers;
    reported_policy_writers_ = writers;
  }
  const auto state = static_cast<motion::GaitState>(gait_state_.load(std::memory_order_relaxed));
  std::string note =
      std::string("gait=") + gait_state_name(state) +
      " policy R=" + std::to_string(active_policy_id_[0].load(std::memory_order_relaxed)) + "/" +
      std::to_string(active_rollout_id_[0].load(std::memory_order_relaxed)) +
      " L=" + std::to_string(active_policy_id_[1].load(std::memory_order_relaxed)) + "/" +
      std::to_string(active_rollout_id_[1].load(std::memory_order_relaxed)) +
      " policies rejected=" + std::to_string(inbox_->rejected()) + "; " + start_note_ + save_note_;
  status_->set_message(note);
}

void TrajectoryService::shutdown() noexcept {
  policy_reader_.reset();    // before inbox_, its sink: waits for a callback in progress
  record_publisher_.stop();  // writes what is still queued
  records_.reset();
  desired_writer_.reset();
  phase_reader_.reset();
  intent_reader_.reset();
  frame_reader_.reset();
  learner_participant_.reset();
}

}  // namespace exo::trajectory
