#include "learner_service.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

#include "core/json_number.hpp"
#include "offline_training.hpp"
#include "samples.hpp"

namespace exo::learner {

namespace {

bool file_exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

// mkdir -p of the directory holding `path` (checkpoint and progress files).
void make_parent_dirs(const std::string& path) {
  for (std::size_t pos = path.find('/', 1); pos != std::string::npos;
       pos = path.find('/', pos + 1)) {
    const std::string dir = path.substr(0, pos);
    if (::mkdir(dir.c_str(), 0755) != 0 && errno != EEXIST) {
      throw std::runtime_error("cannot create directory " + dir + " for " + path + ": " +
                               std::strerror(errno));
    }
  }
}

}  // namespace

void to_sample(const std::array<spgp::Model, kJoints>& models, std::uint32_t model_id,
               exo::IntentModel& out) {
  out.model_id(model_id);
  out.input_dim(static_cast<std::uint16_t>(models[0].input_dim));
  out.num_inducing(static_cast<std::uint16_t>(models[0].num_inducing));
  for (std::size_t j = 0; j < kJoints; ++j) {
    const spgp::Model& m = models[j];
    exo::JointIntentModel& dst = out.joints()[j];
    dst.input_mean(m.input_mean);
    dst.input_scale(m.input_scale);
    dst.output_mean_rad(m.output_mean_rad);
    dst.length_scales(m.length_scales);
    dst.signal_variance(m.signal_variance);
    dst.noise_variance(m.noise_variance);
    dst.inducing_inputs(m.inducing_inputs);
    dst.alpha(m.alpha);
    dst.l_m(m.l_m);
    dst.l_q(m.l_q);
  }
}

void LearnerService::load_config(const config::Node& root,
                                 const std::map<std::string, std::string>& options) {
  config_ = LearnerServiceConfig::from_config(root);
  fresh_ = options.count("fresh") > 0;
  if (auto it = options.find("train-from"); it != options.end()) {
    train_from_ = it->second;
    if (config_.checkpoint_file.empty()) {
      throw config::ConfigError(root.file(), "learner.checkpoint_file",
                                "--train-from writes the learning state there: set it");
    }
  }
}

std::optional<LearnerCheckpoint> LearnerService::load_start_checkpoint() const {
  if (config_.checkpoint_file.empty() || fresh_ || !file_exists(config_.checkpoint_file))
    return std::nullopt;
  auto loaded = load_learner_checkpoint(config_.checkpoint_file);
  if (!loaded) {
    throw std::runtime_error(loaded.error().message +
                             " (start with --fresh to discard it and learn from scratch)");
  }
  return std::move(loaded.value());
}

std::optional<int> LearnerService::run_without_dds(const std::shared_ptr<spdlog::logger>& logger) {
  if (train_from_.empty()) return std::nullopt;
  make_parent_dirs(config_.checkpoint_file);
  const std::optional<LearnerCheckpoint> start = load_start_checkpoint();
  logger->info("event=offline_start recording={} from={} checkpoint={}", train_from_,
               start ? "checkpoint" : (fresh_ ? "fresh(--fresh)" : "fresh"),
               config_.checkpoint_file);
  const OfflineResult r = train_from_recording(config_, start, train_from_);
  const OfflineSummary& s = r.summary;
  if (!s.damaged.empty()) logger->warn("event=recording_damaged reason=\"{}\"", s.damaged);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const OfflineLegSummary& l = s.legs[leg];
    logger->info(
        "event=offline_policy leg={} rollouts={} updated={} kept_checkpoint_mean={} "
        "best_cost={:.4g} median_cost={:.4g} worst_cost={:.4g} effective_rollouts={:.3g} "
        "mean_shift={:.4g}",
        leg, l.rollouts, l.updated, l.kept_checkpoint_mean, l.best_cost, l.median_cost,
        l.worst_cost, l.effective_rollouts, l.mean_shift);
  }
  if (s.intent_trained) {
    logger->info(
        "event=offline_intent points={} seconds={:.2f} rmse_rad=[{:.4f}, {:.4f}, {:.4f}, {:.4f}]",
        s.intent_points, s.intent_seconds, s.intent_rmse_rad[0], s.intent_rmse_rad[1],
        s.intent_rmse_rad[2], s.intent_rmse_rad[3]);
  } else {
    logger->warn("event=offline_intent points={} trained=false reason=\"{}\"", s.intent_points,
                 s.intent_error);
  }
  if (auto e = save_learner_checkpoint(config_.checkpoint_file, r.checkpoint)) {
    throw std::runtime_error("cannot write the checkpoint: " + e->message);
  }
  logger->info(
      "event=offline_done records={} cycle_records={} policies={} unmatched={} bad_cycles={} "
      "checkpoint={}",
      s.records, s.cycle_records, s.policies, s.unmatched, s.bad_cycles, config_.checkpoint_file);
  std::printf("%s\n", summary_json(s).c_str());
  std::fflush(stdout);
  return 0;
}

void LearnerService::configure(service::Context& ctx) {
  logger_ = ctx.logger;
  status_ = ctx.status;
  if (ctx.participant == nullptr) throw std::runtime_error("exo_learner needs DDS");

  for (const std::string* f : {&config_.checkpoint_file, &config_.progress_file}) {
    if (!f->empty()) make_parent_dirs(*f);
  }
  // The learning state: resumed from the checkpoint unless --fresh (or there is none yet).
  std::optional<LearnerCheckpoint> resumed = load_start_checkpoint();
  data_ = std::make_unique<IntentData>(config_.intent);
  if (resumed) {
    try {
      planner_ = std::make_unique<RolloutPlanner>(config_, resumed->planner);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("checkpoint " + config_.checkpoint_file + ": " + e.what() +
                               " (start with --fresh to discard it)");
    }
    model_id_.store(resumed->model_id);
    if (resumed->window_dim == config_.intent.features.size) {
      data_->restore(std::move(resumed->window));
    } else {
      logger_->warn("event=intent_window_dropped reason=\"checkpoint has {} features, config {}\"",
                    resumed->window_dim, config_.intent.features.size);
    }
    logger_->info(
        "event=resumed checkpoint={} updates={} next_policy_id={} intent_points={} model_id={}",
        config_.checkpoint_file, planner_->updates(), resumed->planner.next_policy_id,
        data_->smallest(), model_id_.load());
  } else {
    planner_ = std::make_unique<RolloutPlanner>(config_);
    logger_->info(
        "event=fresh_start reason={} checkpoint={}",
        fresh_ ? "--fresh"
               : (config_.checkpoint_file.empty() ? "no_checkpoint_file" : "no_checkpoint_yet"),
        config_.checkpoint_file.empty() ? "none" : config_.checkpoint_file);
  }
  if (!config_.progress_file.empty()) {
    progress_.open(config_.progress_file,
                   resumed ? std::ios::out | std::ios::app : std::ios::out | std::ios::trunc);
    if (!progress_) {
      throw std::runtime_error("cannot open learner.progress_file " + config_.progress_file);
    }
  }

  record_reader_ = std::make_unique<dds::Reader<exo::CycleRecordPubSubType>>(
      *ctx.participant, dds::topics::kCycleRecord, dds::TopicClass::kRecord, &wake_);
  policy_writer_ = std::make_unique<dds::Writer<exo::PolicyPubSubType>>(
      *ctx.participant, dds::topics::kPolicy, dds::TopicClass::kState);
  model_writer_ = std::make_unique<dds::Writer<exo::IntentModelPubSubType>>(
      *ctx.participant, dds::topics::kIntentModel, dds::TopicClass::kState);
  status_->watch(record_reader_->counters());
  status_->watch(policy_writer_->counters());
  status_->watch(model_writer_->counters());

  counters_.records = &status_->counter("records");
  counters_.rollouts = &status_->counter("rollouts");
  counters_.updates = &status_->counter("updates");
  counters_.mean_cycles = &status_->counter("mean_cycles");
  counters_.unknown_policy = &status_->counter("discarded_unknown_policy");
  counters_.rollout_mismatch = &status_->counter("discarded_rollout_mismatch");
  counters_.stale = &status_->counter("discarded_stale");
  counters_.bad_cycles = &status_->counter("discarded_bad_cycle");
  counters_.lost = &status_->counter("rollouts_lost");
  counters_.policies_published = &status_->counter("policies_published");
  counters_.policies_refused = &status_->counter("policies_refused");
  counters_.models_published = &status_->counter("models_published");
  counters_.training_failures = &status_->counter("training_failures");
  counters_.checkpoint_failures = &status_->counter("checkpoint_failures");

  const learning::PolicyLayout& layout = config_.learning.layout;
  std::string joints;
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (layout.learned[j]) joints += (joints.empty() ? "" : ",") + std::string(kJointNames[j]);
  }
  logger_->info(
      "event=configured motion={} start_policy=\"{}\" joints={} n_shape={} n_gain={} "
      "algorithm={} rollouts_per_update={} explore={} kp_bounds=[{},{}] intent={} features={}",
      config_.motion_source, config_.start_source, joints, layout.n_shape(), layout.n_gain(),
      learning::algorithm_name(config_.learning.shape_gain.algorithm),
      planner_->leg_learner(0) != nullptr
          ? planner_->leg_learner(0)->shape_gain().rollouts_per_update()
          : (planner_->leg_learner(1) != nullptr
                 ? planner_->leg_learner(1)->shape_gain().rollouts_per_update()
                 : 0),
      config_.explore, config_.motion.gains.kp_min_nm_per_rad,
      config_.motion.gains.kp_max_nm_per_rad, config_.intent.enabled, config_.intent.features.size);
  status_->set_state(service::State::kConfigured);
  status_->set_message("waiting for CycleRecords");
}

service::LoopSpec LearnerService::loop_spec() const {
  service::LoopSpec spec;
  spec.kind = service::LoopSpec::Kind::kEvent;
  spec.timeout_ns = 100'000'000;
  spec.period_ns = 100'000'000;
  return spec;
}

void LearnerService::activate() {
  if (config_.intent.enabled) trainer_ = std::make_unique<IntentTrainer>(config_.intent.training);
  const auto now = std::chrono::steady_clock::now();
  last_update_.fill(now);
  publish_policy(planner_->start());
  worker_ = std::thread([this] { run_worker(); });
}

std::int64_t LearnerService::update(std::int64_t) noexcept { return -1; }

void LearnerService::publish_policy(const std::optional<motion::Policy>& policy) {
  if (!policy) return;
  trajectory::to_policy_sample(*policy, policy_sample_);  // exo_trajectory's own conversion
  (void)policy_writer_->write(policy_sample_);
}

void LearnerService::run_worker() {
  try {
    while (!stop_.load()) {
      (void)dds::Wakeup::wait_any({wake_.fd()}, 100'000'000);
      wake_.drain();
      while (!stop_.load() && record_reader_->take(record_sample_)) process(record_sample_);
      handle_training();
    }
  } catch (const std::exception& e) {
    logger_->error("event=worker_failed reason=\"{}\"", e.what());
    exit_request_.store(1);
  }
}

void LearnerService::note_discard(RecordVerdict v, const RecordInput& in) {
  // One line per burst: at most one a second, with the count of the ones not logged.
  const auto now = std::chrono::steady_clock::now();
  if (now - last_discard_log_ < std::chrono::seconds(1)) {
    ++discards_unlogged_;
    return;
  }
  logger_->warn(
      "event=record_discarded reason={} policy_id={} rollout_id={} leg={} "
      "not_logged_since_last={}",
      verdict_name(v), in.policy_id, in.rollout_id, kLegNames[in.leg < kLegs ? in.leg : 0],
      discards_unlogged_);
  discards_unlogged_ = 0;
  last_discard_log_ = now;
}

void LearnerService::process(const exo::CycleRecord& sample) {
  const RecordInput in = to_record_input(sample);
  const RecordOutcome o = planner_->on_record(in);
  switch (o.verdict) {
    case RecordVerdict::kUnknownPolicy:
    case RecordVerdict::kRolloutMismatch:
    case RecordVerdict::kBadCycle:
      note_discard(o.verdict, in);
      if (o.verdict == RecordVerdict::kBadCycle) record_reader_->note_invalid();
      break;
    default:
      break;
  }
  // The intent data do not depend on which policy ran: every well-formed cycle counts.
  if (config_.intent.enabled && o.verdict != RecordVerdict::kBadCycle) data_->add_cycle(in.cycle);
  if (o.update) on_update(*o.update);
  if (o.goal_updated) {
    const learning::PolicyLearner* l = planner_->leg_learner(in.leg);
    logger_->info("event=goal_update leg={} goal_updates={}", kLegNames[in.leg],
                  l != nullptr && l->goal() != nullptr ? l->goal()->updates() : 0);
  }
  publish_policy(o.policy);

  const PlannerCounters& c = planner_->counters();
  counters_.records->store(c.records, std::memory_order_relaxed);
  counters_.rollouts->store(c.accepted, std::memory_order_relaxed);
  counters_.updates->store(planner_->updates(), std::memory_order_relaxed);
  counters_.mean_cycles->store(c.mean_cycles, std::memory_order_relaxed);
  counters_.unknown_policy->store(c.unknown_policy, std::memory_order_relaxed);
  counters_.rollout_mismatch->store(c.rollout_mismatch, std::memory_order_relaxed);
  counters_.stale->store(c.stale, std::memory_order_relaxed);
  counters_.bad_cycles->store(c.bad_cycles, std::memory_order_relaxed);
  counters_.lost->store(c.lost, std::memory_order_relaxed);
  counters_.policies_published->store(c.policies_published, std::memory_order_relaxed);
  counters_.policies_refused->store(c.policies_refused, std::memory_order_relaxed);
  status_->set_state(service::State::kActive);
}

bool LearnerService::save_checkpoint() {
  if (config_.checkpoint_file.empty()) return true;
  LearnerCheckpoint c;
  c.planner = planner_->state();
  c.window = data_->window();
  c.window_dim = config_.intent.features.size;
  c.model_id = model_id_.load();
  if (auto err = save_learner_checkpoint(config_.checkpoint_file, c)) {
    counters_.checkpoint_failures->fetch_add(1, std::memory_order_relaxed);
    logger_->error("event=checkpoint_failed reason=\"{}\"", err->message);
    return false;
  }
  return true;
}

void LearnerService::on_update(const UpdateSummary& u) {
  const auto now = std::chrono::steady_clock::now();
  const double seconds = std::chrono::duration<double>(now - last_update_[u.leg]).count();
  last_update_[u.leg] = now;
  // Checkpoint first: whatever the progress shows is on disk.
  const bool saved = save_checkpoint();
  const double shown_cost = std::isfinite(u.mean_cost) ? u.mean_cost : u.batch_cost;
  last_mean_cost_.store(shown_cost, std::memory_order_relaxed);
  logger_->info(
      "event=update update={} leg={} leg_update={} mean_cost={:.6g} best_cost={:.6g} "
      "batch_cost={:.6g} sigma={:.4g} exploration_shape_rad={:.4g} "
      "exploration_gain_nm_per_rad={:.4g} seconds={:.3f} checkpoint={}",
      u.update, kLegNames[u.leg], u.leg_update, u.mean_cost, u.best_cost, u.batch_cost, u.sigma,
      u.exploration_shape_rad, u.exploration_gain_nm_per_rad, seconds, saved ? "saved" : "failed");
  if (progress_.is_open()) {
    const PlannerCounters& c = planner_->counters();
    progress_ << "{\"update\":" << u.update << ",\"leg\":\"" << kLegNames[u.leg]
              << "\",\"leg_update\":" << u.leg_update
              << ",\"mean_cost\":" << json_number(u.mean_cost)
              << ",\"batch_cost\":" << json_number(u.batch_cost)
              << ",\"best_cost\":" << json_number(u.best_cost)
              << ",\"sigma\":" << json_number(u.sigma)
              << ",\"exploration_shape_rad\":" << json_number(u.exploration_shape_rad)
              << ",\"exploration_gain_nm_per_rad\":" << json_number(u.exploration_gain_nm_per_rad)
              << ",\"seconds\":" << json_number(seconds) << ",\"goal_updates\":" << u.goal_updates
              << ",\"records\":" << c.records << ",\"rollouts\":" << c.accepted
              << ",\"mean_cycles\":" << c.mean_cycles
              << ",\"discarded_unknown_policy\":" << c.unknown_policy
              << ",\"discarded_rollout_mismatch\":" << c.rollout_mismatch
              << ",\"discarded_stale\":" << c.stale << ",\"discarded_bad_cycle\":" << c.bad_cycles
              << ",\"rollouts_lost\":" << c.lost << ",\"checkpoint\":" << (saved ? "true" : "false")
              << ",\"unix_time_s\":" << json_number(static_cast<double>(std::time(nullptr)))
              << "}\n";
    progress_.flush();
  }
}

void LearnerService::handle_training() {
  if (!trainer_) return;
  if (std::optional<TrainedIntent> r = trainer_->poll()) {
    if (!r->error.empty()) {
      counters_.training_failures->fetch_add(1, std::memory_order_relaxed);
      logger_->warn("event=intent_training_failed reason=\"{}\" points={}", r->error, r->points);
    } else {
      const std::uint32_t id = model_id_.load() == UINT32_MAX ? 1 : model_id_.load() + 1;
      model_id_.store(id);
      to_sample(r->models, id, model_sample_);
      const bool ok = model_writer_->write(model_sample_);
      if (ok) counters_.models_published->fetch_add(1, std::memory_order_relaxed);
      logger_->info(
          "event=intent_model model_id={} published={} points={} inducing={} seconds={:.2f} "
          "rmse_rad=[{:.4f},{:.4f},{:.4f},{:.4f}]",
          id, ok, r->points, r->models[0].num_inducing, r->seconds, r->rmse_rad[0], r->rmse_rad[1],
          r->rmse_rad[2], r->rmse_rad[3]);
    }
  }
  if (data_->ready() && !trainer_->busy()) (void)trainer_->submit(data_->snapshot());
}

void LearnerService::report() {
  if (planner_ == nullptr || status_ == nullptr) return;
  const std::uint64_t records = counters_.records->load(std::memory_order_relaxed);
  std::string note = "updates=" + std::to_string(counters_.updates->load()) +
                     " records=" + std::to_string(records) +
                     " last_cost=" + json_number(last_mean_cost_.load()) +
                     " model_id=" + std::to_string(model_id_.load());
  status_->set_message(records == 0 ? "waiting for CycleRecords; " + note : note);
  // Whether the real-time host is reachable: matched CycleRecord writers and Policy readers
  // (one each per exo_trajectory). A change is logged: the link coming and going is visible.
  const std::int32_t writers = record_reader_->counters().writers_matched.load();
  const std::int32_t readers = policy_writer_->counters().readers_matched.load();
  if (writers != reported_record_writers_ || readers != reported_policy_readers_) {
    logger_->info("event=link_matched cycle_record_writers={} policy_readers={}", writers, readers);
    reported_record_writers_ = writers;
    reported_policy_readers_ = readers;
  }
}

void LearnerService::shutdown() noexcept {
  stop_.store(true);
  wake_.signal();
  if (worker_.joinable()) worker_.join();
  try {
    if (planner_ && logger_) {
      const PlannerCounters& c = planner_->counters();
      logger_->info(
          "event=summary updates={} records={} rollouts={} mean_cycles={} "
          "discarded_unknown_policy={} discarded_rollout_mismatch={} discarded_stale={} "
          "discarded_bad_cycle={} rollouts_lost={} policies_published={} policies_refused={} "
          "model_id={}",
          planner_->updates(), c.records, c.accepted, c.mean_cycles, c.unknown_policy,
          c.rollout_mismatch, c.stale, c.bad_cycles, c.lost, c.policies_published,
          c.policies_refused, model_id_.load());
    }
    if (planner_ && !save_checkpoint()) {
      // Logged in save_checkpoint().
    }
  } catch (const std::exception& e) {
    if (logger_) logger_->error("event=checkpoint_failed reason=\"{}\"", e.what());
  }
  trainer_.reset();
  model_writer_.reset();
  policy_writer_.reset();
  record_reader_.reset();
  if (progress_.is_open()) progress_.close();
}

}  // namespace exo::learner
