#pragma once
/// exo_learner: learns the RMP policy online (PI^2 family, one rollout per leg gait cycle) and
/// the SPGP intent model, over DDS. The logic without DDS is RolloutPlanner (matching, bounds,
/// per-leg learners), IntentData / IntentTrainer (SPGP data and training thread) and the
/// checkpoint; this class wires them to the topics.
///
/// Threads: exo_learner has no real-time work. The runner's loop thread only idles (update()
/// returns at once); a worker thread started in activate() takes CycleRecords (woken by the
/// reader), runs the planner, publishes Policy, saves checkpoints and writes the progress; a
/// training thread (IntentTrainer) fits the SPGP, and the worker publishes the IntentModel it
/// produces. The status thread (report()) reads atomics only.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "dds/endpoints.hpp"
#include "dds/wakeup.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/intent_modelPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "intent_data.hpp"
#include "learner_checkpoint.hpp"
#include "learner_config.hpp"
#include "record_input.hpp"
#include "rollout_planner.hpp"
#include "service/service.hpp"

namespace exo::learner {

/// motion::Policy -> Policy sample.
void to_sample(const motion::Policy& policy, exo::Policy& out);
/// Four joint models -> IntentModel sample (the form exo_gait_phase's convert_model reads).
void to_sample(const std::array<spgp::Model, kJoints>& models, std::uint32_t model_id,
               exo::IntentModel& out);

class LearnerService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  void configure(service::Context& ctx) override;
  service::LoopSpec loop_spec() const override;
  void activate() override;
  /// Nothing to do on the loop thread (see file comment). Real-time safe.
  std::int64_t update(std::int64_t now_ns) noexcept override;
  void report() override;
  void shutdown() noexcept override;
  int exit_request() const noexcept override { return exit_request_.load(); }
  /// --train-from RECORDING: offline training into the checkpoint (offline_training.hpp), then
  /// exit 0; without the option nullopt (the service runs online).
  std::optional<int> run_without_dds(const std::shared_ptr<spdlog::logger>& logger) override;

 private:
  void run_worker();
  void process(const exo::CycleRecord& sample);
  void publish_policy(const std::optional<motion::Policy>& policy);
  void on_update(const UpdateSummary& u);
  void handle_training();
  bool save_checkpoint();
  void note_discard(RecordVerdict v, const RecordInput& in);
  /// The checkpoint to start from: nullopt with --fresh, without a checkpoint_file or before
  /// the first one exists. Throws std::runtime_error naming the file when it cannot be used.
  std::optional<LearnerCheckpoint> load_start_checkpoint() const;

  LearnerServiceConfig config_;
  bool fresh_ = false;
  std::string train_from_;  ///< --train-from: the recording to learn from offline
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;

  std::unique_ptr<RolloutPlanner> planner_;
  std::unique_ptr<IntentData> data_;
  std::unique_ptr<IntentTrainer> trainer_;
  std::atomic<std::uint32_t> model_id_{0};  // written by the worker, read by report()
  std::ofstream progress_;

  dds::Wakeup wake_;
  std::unique_ptr<dds::Reader<exo::CycleRecordPubSubType>> record_reader_;
  std::unique_ptr<dds::Writer<exo::PolicyPubSubType>> policy_writer_;
  std::unique_ptr<dds::Writer<exo::IntentModelPubSubType>> model_writer_;
  // report(): the matched link endpoints at the last report, to log changes.
  std::int32_t reported_record_writers_ = -1;
  std::int32_t reported_policy_readers_ = -1;
  exo::CycleRecord record_sample_;
  exo::Policy policy_sample_;
  exo::IntentModel model_sample_;

  std::thread worker_;
  std::atomic<bool> stop_{false};
  std::atomic<int> exit_request_{kKeepRunning};
  std::array<std::chrono::steady_clock::time_point, kLegs> last_update_{};
  std::chrono::steady_clock::time_point last_discard_log_{};
  std::uint64_t discards_unlogged_ = 0;

  struct Counters {
    std::atomic<std::uint64_t>* records = nullptr;
    std::atomic<std::uint64_t>* rollouts = nullptr;
    std::atomic<std::uint64_t>* updates = nullptr;
    std::atomic<std::uint64_t>* mean_cycles = nullptr;
    std::atomic<std::uint64_t>* unknown_policy = nullptr;
    std::atomic<std::uint64_t>* rollout_mismatch = nullptr;
    std::atomic<std::uint64_t>* stale = nullptr;
    std::atomic<std::uint64_t>* bad_cycles = nullptr;
    std::atomic<std::uint64_t>* lost = nullptr;
    std::atomic<std::uint64_t>* policies_published = nullptr;
    std::atomic<std::uint64_t>* policies_refused = nullptr;
    std::atomic<std::uint64_t>* models_published = nullptr;
    std::atomic<std::uint64_t>* training_failures = nullptr;
    std::atomic<std::uint64_t>* checkpoint_failures = nullptr;
  } counters_;
  std::atomic<double> last_mean_cost_{0.0};
};

}  // namespace exo::learner
