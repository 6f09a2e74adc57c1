#pragma once
/// exo_trajectory: for every GaitPhase sample, the desired joint motion and impedance of the four
/// RMPs (DesiredTrajectory, Eq. 16, 23-25), with the seq and source stamp of the SensorFrame it
/// derives from and the policy and rollout each leg runs; at the end of every gait cycle of a leg
/// its CycleRecord (the rollout the learner scores). The computing core is
/// motion::TrajectoryGenerator; this service only moves samples.
///
/// Threads and hand-overs (the real-time thread takes no lock and allocates nothing):
///   * real-time thread (update()): drains SensorFrame and IntentEstimate into small rings keyed
///     by seq (one with a non-finite value is refused and counted: the newest good one stands
///     in), takes each GaitPhase (refused and counted when its seq is more than the ring ahead
///     of the newest SensorFrame; a non-finite or stale one is counted by the generator), matches
///     the frame and intent of its seq (else the newest, counted), steps the generator, queues
///     DesiredTrajectory (RtWriter) and completed cycles (CycleRecordQueue); offers queued policies
///     to the generator (applied per leg at its next heel strike).
///   * Fast DDS listener thread (PolicyInbox): converts each Policy sample, validates it
///     (motion::PolicyValidator), logs a rejection, pushes an accepted one into a lock-free SPSC
///     queue for the real-time thread and leaves its mean for the status thread to persist.
///   * publisher thread: writes DesiredTrajectory and converts + writes CycleRecord (the points
///     sequence allocates, so that happens here).
///   * status thread (report()): persists the accepted mean policy (atomic file write) and sets
///     the status message.
///
/// Start-up policy: `<policy_dir>/<pilot>.policy` when it exists and is intact and valid; a
/// damaged or invalid file is refused with one error line (status says so) and the default is
/// used: `default_policy.file`, else imitation of `default_policy.profile`, else a flat policy
/// (goal 0, constant K_P = kp_initial).

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "dds/endpoints.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/intent_estimatePubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "motion/generator.hpp"
#include "motion/motion_config.hpp"
#include "motion/policy.hpp"
#include "rt/spsc_queue.hpp"
#include "service/service.hpp"

namespace exo::trajectory {

/// Settings of the `trajectory:` and `motion:` sections. Not real-time: read in load_config().
struct TrajectoryConfig {
  motion::MotionConfig motion;      ///< RMPs, bases, gain bounds, policy bounds, recorder
  std::string pilot = "default";    ///< names the persisted policy file; [A-Za-z0-9_.-]+
  std::string policy_dir;           ///< where <pilot>.policy lives; "" = no persistence
  std::string default_policy_file;  ///< a policy file to start from; "" = imitation
  std::string default_profile;      ///< gait profile imitated for the default; "" = flat
  /// `learner_dds:` (same keys as `dds:`): a second participant for the learner's topics
  /// (Policy in, CycleRecord out), e.g. UDP to a learner on another host while the real-time
  /// topics stay on the shared-memory participant. Absent: the learner's topics use `dds:`.
  std::optional<dds::DdsConfig> learner_dds;
  /// Reads both sections (every key optional). `options` may carry "pilot" (command line).
  /// Throws config::ConfigError naming the key.
  static TrajectoryConfig from_config(const config::Node& root,
                                      const std::map<std::string, std::string>& options);
};

/// The start-up policy and where it came from.
struct StartPolicy {
  motion::Policy policy;
  std::string source;   ///< e.g. "file /var/tmp/exo/policies/default.policy", "imitation of ..."
  std::string refused;  ///< why the pilot's persisted file was refused ("" when not)
};

/// Chooses the start-up policy (see file comment). Throws config::ConfigError when the
/// configured default (file or profile) cannot be used. Not real-time.
StartPolicy choose_start_policy(const TrajectoryConfig& config, const std::string& config_file);

/// Path of the pilot's persisted mean policy ("" when persistence is off).
std::string policy_path(const TrajectoryConfig& config);

/// Receives Policy samples on Fast DDS's listener thread, validates them and hands accepted ones
/// to the real-time thread through a lock-free queue (the only lock is among listener threads).
class PolicyInbox final : public dds::ReaderSink<exo::Policy> {
 public:
  static constexpr std::size_t kDepth = 4;

  PolicyInbox(const motion::MotionConfig& config, std::shared_ptr<spdlog::logger> logger);

  void on_sample(const exo::Policy& sample, const dds::TakeInfo& info) noexcept override;

  /// Real-time thread: the oldest accepted policy not yet taken.
  bool pop_into(motion::Policy& out) noexcept { return queue_->pop_into(out); }

  /// Status thread: the mean of the newest accepted policy, if one arrived since the last call.
  std::optional<motion::Policy> take_mean();

  std::uint64_t received() const noexcept { return received_.load(std::memory_order_relaxed); }
  std::uint64_t rejected() const noexcept { return rejected_.load(std::memory_order_relaxed); }
  std::uint64_t queue_drops() const noexcept {
    return queue_drops_.load(std::memory_order_relaxed);
  }

 private:
  motion::PolicyValidator validator_;
  std::shared_ptr<spdlog::logger> logger_;
  std::unique_ptr<rt::SpscQueue<motion::Policy, kDepth>> queue_;
  std::mutex producer_mutex_;  // Fast DDS listener threads only
  motion::Policy scratch_;     // guarded by producer_mutex_
  std::mutex mean_mutex_;      // listener and status threads only
  std::optional<motion::Policy> mean_;
  std::atomic<std::uint64_t> received_{0};
  std::atomic<std::uint64_t> rejected_{0};
  std::atomic<std::uint64_t> queue_drops_{0};
};

/// Completed cycles from the real-time thread, converted and written on the publisher thread.
class CycleRecordQueue final : public dds::Drainable {
 public:
  static constexpr std::size_t kDepth = 4;

  CycleRecordQueue(dds::Participant& participant, dds::PublisherThread& publisher);

  /// Real-time safe: copies the cycle (fixed size) and wakes the publisher thread. False (and
  /// counted) when the queue is full.
  bool push(const motion::CycleData& cycle) noexcept;
  void drain() noexcept override;

  const dds::WriterCounters& counters() const noexcept { return writer_.counters(); }
  std::uint64_t queue_drops() const noexcept {
    return queue_drops_.load(std::memory_order_relaxed);
  }

 private:
  dds::Writer<exo::CycleRecordPubSubType> writer_;
  dds::PublisherThread& publisher_;
  std::unique_ptr<rt::SpscQueue<motion::CycleData, kDepth>> queue_;
  std::unique_ptr<motion::CycleData> popped_;  // publisher thread only
  exo::CycleRecord record_;                    // publisher thread only
  std::atomic<std::uint64_t> queue_drops_{0};
};

class TrajectoryService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  void configure(service::Context& ctx) override;
  service::LoopSpec loop_spec() const override;
  /// Starts the CycleRecord writer thread.
  void activate() override;
  /// Real-time: offers queued policies, then processes every queued GaitPhase.
  std::int64_t update(std::int64_t now_ns) noexcept override;
  /// Status thread: persists the accepted mean policy, sets the status message.
  void report() override;
  void shutdown() noexcept override;

 private:
  static constexpr std::size_t kRing = 16;  // frames and intents kept for matching by seq

  void take_frames(std::int64_t now_ns) noexcept;
  void process(const exo::GaitPhase& phase, std::int64_t now_ns) noexcept;
  void persist_mean();

  TrajectoryConfig config_;
  std::string config_file_;
  StartPolicy start_;  // chosen in load_config(), used in configure()
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;
  logging::RtLog* rt_log_ = nullptr;
  std::string start_note_;  // where the start-up policy came from (status message)

  std::unique_ptr<motion::TrajectoryGenerator> generator_;
  std::unique_ptr<dds::Participant> learner_participant_;  // with `learner_dds:` only
  // CycleRecords are written on their own ordinary thread, not on the real-time publisher
  // thread that writes DesiredTrajectory: a reliable write towards a learner whose link is slow
  // or down must never delay the real-time topic (the learner link test measured a 755 ms gap
  // in the loop when they shared one thread).
  dds::PublisherThread record_publisher_;
  std::unique_ptr<PolicyInbox> inbox_;
  std::unique_ptr<dds::Reader<exo::PolicyPubSubType>> policy_reader_;
  std::unique_ptr<dds::RtReader<exo::SensorFramePubSubType>> frame_reader_;
  std::unique_ptr<dds::RtReader<exo::IntentEstimatePubSubType>> intent_reader_;
  std::unique_ptr<dds::RtReader<exo::GaitPhasePubSubType>> phase_reader_;
  std::unique_ptr<dds::RtWriter<exo::DesiredTrajectoryPubSubType>> desired_writer_;
  std::unique_ptr<CycleRecordQueue> records_;

  // Status thread only.
  std::optional<motion::Policy> last_saved_;
  std::uint64_t saves_ = 0;
  std::uint64_t save_failures_ = 0;
  std::string save_note_;

  // Real-time thread only.
  std::array<exo::SensorFrame, kRing> frames_{};
  std::array<exo::IntentEstimate, kRing> intents_{};
  exo::SensorFrame frame_in_;
  exo::IntentEstimate intent_in_;
  exo::GaitPhase phase_in_;
  exo::DesiredTrajectory desired_;
  std::unique_ptr<motion::Policy> offered_;
  bool have_frame_ = false;
  bool have_intent_ = false;
  bool started_ = false;
  std::uint64_t newest_frame_seq_ = 0;
  std::uint64_t newest_intent_seq_ = 0;
  std::array<std::uint32_t, kLegs> last_policy_id_{};
  std::array<std::uint32_t, kLegs> last_rollout_id_{};
  std::uint64_t unmatched_frames_ = 0;
  std::uint64_t unmatched_intents_ = 0;
  std::uint64_t offered_rejected_ = 0;

  // Read by report().
  std::array<std::atomic<std::uint32_t>, kLegs> active_policy_id_{};
  std::array<std::atomic<std::uint32_t>, kLegs> active_rollout_id_{};
  std::atomic<std::uint8_t> gait_state_{0};

  struct Counters {
    std::atomic<std::uint64_t>* gait_samples = nullptr;
    std::atomic<std::uint64_t>* desired_published = nullptr;
    std::atomic<std::uint64_t>* stale_samples = nullptr;
    std::atomic<std::uint64_t>* seq_restarts = nullptr;
    std::atomic<std::uint64_t>* invalid_inputs = nullptr;
    std::atomic<std::uint64_t>* unmatched_frames = nullptr;
    std::atomic<std::uint64_t>* unmatched_intents = nullptr;
    std::atomic<std::uint64_t>* gain_clamped = nullptr;
    std::atomic<std::uint64_t>* dt_clamped = nullptr;
    std::atomic<std::uint64_t>* policies_received = nullptr;
    std::atomic<std::uint64_t>* policies_rejected = nullptr;
    std::atomic<std::uint64_t>* policies_applied = nullptr;
    std::atomic<std::uint64_t>* policies_superseded = nullptr;
    std::atomic<std::uint64_t>* rollouts_reverted = nullptr;
    std::atomic<std::uint64_t>* cycles_completed = nullptr;
    std::atomic<std::uint64_t>* cycles_discarded = nullptr;
    std::atomic<std::uint64_t>* record_queue_drops = nullptr;
    std::atomic<std::uint64_t>* policy_queue_drops = nullptr;
    std::atomic<std::uint64_t>* policy_saves = nullptr;
    std::atomic<std::uint64_t>* policy_save_failures = nullptr;
    std::atomic<std::uint64_t>* learner_record_readers = nullptr;  ///< CycleRecord readers matched
    std::atomic<std::uint64_t>* learner_policy_writers = nullptr;  ///< Policy writers matched
    std::atomic<std::uint64_t>* rejected_frames = nullptr;   ///< SensorFrames with non-finite q
    std::atomic<std::uint64_t>* rejected_intents = nullptr;  ///< non-finite IntentEstimates
    std::atomic<std::uint64_t>* phases_ahead = nullptr;      ///< GaitPhase seq ahead of every frame
  } counters_;
  // report(): the learner link's matched endpoints at the last report, to log changes.
  std::int32_t reported_record_readers_ = -1;
  std::int32_t reported_policy_writers_ = -1;
};

}  // namespace exo::trajectory
