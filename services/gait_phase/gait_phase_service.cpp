#include "gait_phase_service.hpp"

#include <bit>
#include <cmath>
#include <span>

#include "core/seq.hpp"
#include "rt/rt_settings.hpp"

namespace exo::gait_phase {

namespace {
// Real-time log event codes.
enum Event : std::uint16_t {
  kEvModelSwitch = 1,
  kEvGaitState,
  kEvFrameRejected,
  kEvFrameStale,
  kEvSeqRestart,
};

const char* gait_state_name(gait::GaitState s) {
  switch (s) {
    case gait::GaitState::kStanding:
      return "standing";
    case gait::GaitState::kWalking:
      return "walking";
    case gait::GaitState::kLost:
      return "lost";
  }
  return "?";
}
}  // namespace

GaitPhaseConfig GaitPhaseConfig::from_config(const config::Node& root) {
  GaitPhaseConfig c;
  const std::optional<config::Node> node = root.child_if("gait_phase");
  const config::Node n = node ? *node : config::Document::empty().root();
  c.estimator = gait::PhaseEstimatorConfig::from_config(n);
  c.features = spgp::FeatureSet::from_config(n);
  c.fallback_variance_rad2 =
      n.get_or_in("fallback_variance_rad2", c.fallback_variance_rad2, 1e-6, 100.0);
  if (auto l = root.child_if("learner_dds")) {
    c.learner_dds = dds::DdsConfig::from_config(*l, "exo_gait_phase_learner_link");
  }
  return c;
}

std::optional<std::string> convert_model(const exo::IntentModel& sample,
                                         const spgp::FeatureSet& features,
                                         std::array<spgp::Model, kJoints>& out) {
  if (sample.model_id() == 0) return std::string("model_id 0 is reserved for the fallback");
  const std::size_t m = sample.num_inducing();
  const std::size_t d = sample.input_dim();
  if (m == 0 || m > spgp::kMaxInducing) {
    return "num_inducing " + std::to_string(m) + " is outside 1.." +
           std::to_string(spgp::kMaxInducing) + " (the bound of the predictor)";
  }
  if (d != features.size) {
    return "input_dim " + std::to_string(d) + " does not match the " +
           std::to_string(features.size) + " configured features";
  }
  for (std::size_t j = 0; j < kJoints; ++j) {
    const exo::JointIntentModel& src = sample.joints()[j];
    spgp::Model& dst = out[j];
    dst.input_dim = d;
    dst.num_inducing = m;
    dst.input_mean = src.input_mean();
    dst.input_scale = src.input_scale();
    dst.output_mean_rad = src.output_mean_rad();
    dst.length_scales = src.length_scales();
    dst.signal_variance = src.signal_variance();
    dst.noise_variance = src.noise_variance();
    dst.inducing_inputs = src.inducing_inputs();
    dst.alpha = src.alpha();
    dst.l_m = src.l_m();
    dst.l_q = src.l_q();
    if (!std::isfinite(dst.output_mean_rad)) {
      return std::string(kJointNames[j]) + ": output_mean_rad is not finite";
    }
    if (const spgp::Status s = dst.validate(); !s.ok()) {
      return std::string(kJointNames[j]) + ": " + s.reason;
    }
  }
  return std::nullopt;
}

void GaitPhaseService::load_config(const config::Node& root,
                                   const std::map<std::string, std::string>&) {
  config_ = GaitPhaseConfig::from_config(root);
}

void GaitPhaseService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  rt_log_ = ctx.rt_log;
  if (ctx.participant == nullptr) throw std::runtime_error("exo_gait_phase needs DDS");

  estimator_ = std::make_unique<gait::PhaseEstimator>(config_.estimator);
  for (auto& b : banks_) b = std::make_unique<Bank>();

  frame_reader_ = std::make_unique<dds::RtReader<exo::SensorFramePubSubType>>(
      *ctx.participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, ctx.wakeup);
  phase_writer_ = std::make_unique<dds::RtWriter<exo::GaitPhasePubSubType>>(
      *ctx.participant, dds::topics::kGaitPhase, dds::TopicClass::kRealTime, *ctx.publisher);
  intent_writer_ = std::make_unique<dds::RtWriter<exo::IntentEstimatePubSubType>>(
      *ctx.participant, dds::topics::kIntentEstimate, dds::TopicClass::kRealTime, *ctx.publisher);
  {
    // The learner link is not real-time: its participant's threads (and the reader's) run
    // SCHED_OTHER, so whatever happens on the link cannot take a CPU from the loop
    // (docs/architecture.md, "Learner on another host").
    const rt::ScopedSchedOther ordinary_threads;
    if (config_.learner_dds) {
      learner_participant_ = std::make_unique<dds::Participant>(*config_.learner_dds);
      logger_->info("event=learner_link {}", learner_participant_->describe());
    }
    model_reader_ = std::make_unique<dds::Reader<exo::IntentModelPubSubType>>(
        learner_participant_ ? *learner_participant_ : *ctx.participant, dds::topics::kIntentModel,
        dds::TopicClass::kState);
  }
  status_->watch(frame_reader_->counters());
  status_->watch(phase_writer_->counters());
  status_->watch(intent_writer_->counters());
  status_->watch(model_reader_->counters());

  counters_.frames = &status_->counter("frames");
  counters_.heel_strikes = &status_->counter("heel_strikes");
  counters_.missed_heel_strikes = &status_->counter("missed_heel_strikes");
  counters_.rejected_periods = &status_->counter("rejected_periods");
  counters_.bad_stamps = &status_->counter("bad_stamps");
  counters_.models_accepted = &status_->counter("models_accepted");
  counters_.models_rejected = &status_->counter("models_rejected");
  counters_.rejected_frames = &status_->counter("rejected_frames");
  counters_.stale_frames = &status_->counter("stale_frames");
  counters_.seq_restarts = &status_->counter("seq_restarts");

  rt_log_->define(kEvModelSwitch, spdlog::level::info,
                  "event=model_in_use model_id={i0} bank={i1}");
  rt_log_->define(kEvGaitState, spdlog::level::info, "event=gait_state state={i0} seq={i1}");
  rt_log_->define(kEvFrameRejected, spdlog::level::warn,
                  "event=frame_rejected reason=\"non-finite q, qd or cuff force, or bad stamp\" "
                  "seq={i0} kept_seq={i1}");
  rt_log_->define(kEvFrameStale, spdlog::level::warn,
                  "event=frame_rejected reason=\"seq repeated or going back\" seq={i0} "
                  "last_seq={i1}");
  rt_log_->define(kEvSeqRestart, spdlog::level::warn, "event=seq_restart seq={i0} last_seq={i1}");

  std::string names;
  for (std::size_t i = 0; i < config_.features.size; ++i) {
    names += (i == 0 ? "" : ",") + std::string(spgp::feature_name(config_.features.features[i]));
  }
  logger_->info("event=configured features={} fallback_variance_rad2={} max_inducing={}", names,
                config_.fallback_variance_rad2, spgp::kMaxInducing);
  status_->set_state(service::State::kConfigured);
  status_->set_message("waiting for SensorFrame; intent: fallback (measured q)");
}

service::LoopSpec GaitPhaseService::loop_spec() const {
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kEvent;
  spec.timeout_ns = 10'000'000;
  spec.period_ns = 1'000'000;  // nominal SensorFrame period, for the jitter statistics
  return spec;
}

std::int64_t GaitPhaseService::update(std::int64_t now_ns) noexcept {
  // A newly loaded bank is taken at the start of a cycle, never inside one.
  const int requested = requested_bank_.load(std::memory_order_acquire);
  if (requested != current_bank_) {
    current_bank_ = requested;
    acknowledged_bank_.store(requested, std::memory_order_release);
    rt_log_->record(kEvModelSwitch, now_ns,
                    requested == kNoBank ? 0
                                         : static_cast<std::int64_t>(
                                               bank_model_id_[static_cast<std::size_t>(requested)]),
                    requested);
  }
  std::int64_t stamp = -1;
  while (frame_reader_->take(frame_)) {
    if (!accept(frame_)) continue;
    process(frame_);
    stamp = frame_.source_stamp_ns();
  }
  return stamp;
}

bool GaitPhaseService::accept(const exo::SensorFrame& frame) noexcept {
  bool finite = frame.source_stamp_ns() > 0;
  for (std::size_t j = 0; j < kJoints; ++j) {
    finite = finite && std::isfinite(frame.q_rad()[j]) && std::isfinite(frame.qd_rad_s()[j]) &&
             std::isfinite(frame.cuff_force_n()[j]);
  }
  const auto seq = static_cast<std::int64_t>(frame.seq());
  const auto last = static_cast<std::int64_t>(last_seq_);
  if (!finite) {
    // Nothing of it is used (the features and the fallback keep the last good frame): a frame
    // with a broken reading has no GaitPhase and no IntentEstimate, downstream bridges the gap.
    counters_.rejected_frames->store(++rejected_frames_, std::memory_order_relaxed);
    frame_reader_->note_invalid();
    rt_log_->record(kEvFrameRejected, frame.source_stamp_ns(), seq, last);
    return false;
  }
  if (have_seq_ && frame.seq() <= last_seq_) {
    if (!is_seq_restart(frame.seq(), last_seq_)) {
      // A repeated or late frame: its seq was answered (or passed) already.
      counters_.stale_frames->store(++stale_frames_, std::memory_order_relaxed);
      frame_reader_->note_invalid();
      rt_log_->record(kEvFrameStale, frame.source_stamp_ns(), seq, last);
      return false;
    }
    counters_.seq_restarts->store(++seq_restarts_, std::memory_order_relaxed);
    rt_log_->record(kEvSeqRestart, frame.source_stamp_ns(), seq, last);
  }
  have_seq_ = true;
  last_seq_ = frame.seq();
  return true;
}

void GaitPhaseService::process(const exo::SensorFrame& frame) noexcept {
  gait::GaitInput in;
  in.stamp_ns = frame.source_stamp_ns();
  for (std::size_t l = 0; l < kLegs; ++l) {
    in.heel_contact[l] = frame.heel_contact()[l];
    in.toe_contact[l] = frame.toe_contact()[l];
  }
  const gait::GaitOutput& out = estimator_->update(in);

  phase_.seq(frame.seq());
  phase_.source_stamp_ns(frame.source_stamp_ns());
  for (std::size_t j = 0; j < kJoints; ++j) {
    phase_.phase_rad()[j] = out.phase_rad[static_cast<int>(j)];
    phase_.amplitude()[j] = out.amplitude[static_cast<int>(j)];
  }
  phase_.omega_rad_s(out.omega_rad_s);
  phase_.step_count(out.step_count);
  phase_.heel_strike_mask(out.heel_strike_mask);
  phase_.state(static_cast<exo::GaitState>(static_cast<std::uint8_t>(out.state)));
  (void)phase_writer_->publish(phase_);

  // The features come from the previous frame (x = (q_{k-1}, F, ...)); the first frame has no
  // predecessor and stands in for it.
  spgp::FeatureFrame current;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const int i = static_cast<int>(j);
    current.q_prev_rad[i] = frame.q_rad()[j];
    current.qd_prev_rad_s[i] = frame.qd_rad_s()[j];
    current.cuff_force_n[i] = frame.cuff_force_n()[j];
  }
  if (!have_prev_) {
    features_prev_ = current;
    have_prev_ = true;
  }

  intent_.seq(frame.seq());
  intent_.source_stamp_ns(frame.source_stamp_ns());
  if (current_bank_ == kNoBank) {
    for (std::size_t j = 0; j < kJoints; ++j) {
      intent_.q_intent_rad()[j] = frame.q_rad()[j];
      intent_.variance_rad2()[j] = config_.fallback_variance_rad2;
    }
    intent_.model_id(0);
  } else {
    const auto b = static_cast<std::size_t>(current_bank_);
    const Bank& bank = *banks_[b];
    std::array<double, spgp::kMaxInputs> x{};
    const std::span<double> xs(x.data(), config_.features.size);
    for (std::size_t j = 0; j < kJoints; ++j) {
      spgp::make_input(config_.features, j, features_prev_, xs);
      const spgp::Prediction p = bank[j].predict(xs);
      intent_.q_intent_rad()[j] = p.mean;
      intent_.variance_rad2()[j] = p.variance;
    }
    intent_.model_id(bank_model_id_[b]);
  }
  (void)intent_writer_->publish(intent_);
  features_prev_ = current;

  const auto previous_state =
      static_cast<gait::GaitState>(gait_state_.load(std::memory_order_relaxed));
  if (out.state != previous_state) {
    gait_state_.store(static_cast<std::uint8_t>(out.state), std::memory_order_relaxed);
    rt_log_->record(kEvGaitState, frame.source_stamp_ns(), static_cast<std::int64_t>(out.state),
                    static_cast<std::int64_t>(frame.seq()));
  }
  heel_strikes_ += static_cast<std::uint64_t>(std::popcount(out.heel_strike_mask));
  counters_.frames->fetch_add(1, std::memory_order_relaxed);
  counters_.heel_strikes->store(heel_strikes_, std::memory_order_relaxed);
  counters_.missed_heel_strikes->store(out.counters.missed_heel_strikes, std::memory_order_relaxed);
  counters_.rejected_periods->store(out.counters.rejected_periods, std::memory_order_relaxed);
  counters_.bad_stamps->store(out.counters.bad_stamps, std::memory_order_relaxed);
  status_->set_state(service::State::kActive);
}

void GaitPhaseService::take_models() {
  while (true) {
    const int acknowledged = acknowledged_bank_.load(std::memory_order_acquire);
    // The previous switch is not complete: the real-time thread may still be moving off the bank
    // we would fill. The sample stays in the reader until the next report().
    if (requested_bank_.load(std::memory_order_relaxed) != acknowledged) return;
    if (!model_reader_->take(model_sample_)) return;
    if (std::optional<std::string> why = convert_model(model_sample_, config_.features, models_)) {
      ++rejected_;
      counters_.models_rejected->store(rejected_, std::memory_order_relaxed);
      model_reader_->note_invalid();
      logger_->warn("event=model_rejected model_id={} reason=\"{}\" kept_model_id={}",
                    model_sample_.model_id(), *why, last_model_id_);
      continue;
    }
    const std::size_t target = acknowledged == 0 ? 1 : 0;
    Bank& bank = *banks_[target];
    bool loaded = true;
    for (std::size_t j = 0; j < kJoints && loaded; ++j) {
      if (const spgp::Status s = bank[j].load(models_[j]); !s.ok()) {
        // convert_model() ran the same validation, so this is unexpected; the bank is not used.
        ++rejected_;
        counters_.models_rejected->store(rejected_, std::memory_order_relaxed);
        model_reader_->note_invalid();
        logger_->warn("event=model_rejected model_id={} reason=\"{}: {}\" kept_model_id={}",
                      model_sample_.model_id(), kJointNames[j], s.reason, last_model_id_);
        loaded = false;
      }
    }
    if (!loaded) continue;
    bank_model_id_[target] = model_sample_.model_id();
    requested_bank_.store(static_cast<int>(target), std::memory_order_release);
    ++accepted_;
    counters_.models_accepted->store(accepted_, std::memory_order_relaxed);
    last_model_id_ = model_sample_.model_id();
    logger_->info("event=model_accepted model_id={} input_dim={} num_inducing={} bank={}",
                  model_sample_.model_id(), model_sample_.input_dim(), model_sample_.num_inducing(),
                  target);
  }
}

void GaitPhaseService::report() {
  take_models();
  const auto state = static_cast<gait::GaitState>(gait_state_.load(std::memory_order_relaxed));
  std::string note = std::string("gait=") + gait_state_name(state) + " intent=";
  note += last_model_id_ == 0 ? std::string("fallback (measured q)")
                              : "model " + std::to_string(last_model_id_);
  note +=
      " models accepted=" + std::to_string(accepted_) + " rejected=" + std::to_string(rejected_);
  status_->set_message(note);
}

void GaitPhaseService::shutdown() noexcept {
  model_reader_.reset();
  intent_writer_.reset();
  phase_writer_.reset();
  frame_reader_.reset();
  learner_participant_.reset();
}

}  // namespace exo::gait_phase
