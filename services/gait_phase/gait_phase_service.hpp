#pragma once
/// exo_gait_phase: for every SensorFrame, the gait phase of the coupled oscillators (GaitPhase,
/// gait::PhaseEstimator, Eq. 12-15, 19) and the pilot's intended joint angles (IntentEstimate,
/// SPGP Eq. 10-11), both stamped with the frame's `seq` and `source_stamp_ns`.
///
/// Bad input: a SensorFrame with a non-finite q, qd or cuff force, or whose seq repeats or goes
/// back, is rejected (counted in `rejected_frames` / `stale_frames` and in the reader's
/// rejected samples, logged rate-limited) and gives no output: the last good frame stays the
/// one the features and the fallback use.
///
/// Intent fallback: until a valid IntentModel has been accepted, IntentEstimate carries the
/// measured joint angle q of the frame as the intended angle, with the configured
/// `fallback_variance_rad2` for every joint and model_id 0.
///
/// Model hand-over (no lock, no allocation on the real-time thread). Two banks of four
/// preallocated spgp::Predictor. The status thread (report(), 1 Hz) takes IntentModel samples,
/// validates them and loads an accepted model into the bank the real-time thread is NOT using,
/// then publishes that bank's index in `requested_bank_`. The real-time thread reads
/// `requested_bank_` at the start of each update() and, when it changed, switches and stores the
/// index in `acknowledged_bank_`. The status thread touches a bank only when
/// requested == acknowledged (the previous switch is complete) and the bank is not the
/// acknowledged one; otherwise the sample waits in the reader until the next report().

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "dds/endpoints.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/intent_estimatePubSubTypes.h"
#include "exo_types/intent_modelPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "gait/phase_estimator.hpp"
#include "learning/spgp/features.hpp"
#include "learning/spgp/model.hpp"
#include "learning/spgp/predictor.hpp"
#include "service/service.hpp"

namespace exo::gait_phase {

/// Settings of the `gait_phase:` section. Not real-time: read in load_config().
struct GaitPhaseConfig {
  gait::PhaseEstimatorConfig
      estimator;              ///< coupling, reset, frequency, contacts, events, amplitude
  spgp::FeatureSet features;  ///< SPGP input features; an IntentModel must match D
  double fallback_variance_rad2 = 0.25;  ///< variance reported with the fallback q [rad^2]
  /// `learner_dds:` (same keys as `dds:`): a second participant for IntentModel from a learner
  /// on another host (e.g. UDP); absent: IntentModel on the `dds:` participant.
  std::optional<dds::DdsConfig> learner_dds;

  /// Reads `gait_phase:` (optional; every key has a default). Throws config::ConfigError.
  static GaitPhaseConfig from_config(const config::Node& root);
};

/// Converts an IntentModel sample into four spgp::Model and checks them against the bounds and
/// the configured feature set: model_id != 0, M (num_inducing) in 1..spgp::kMaxInducing, D equal
/// to `features.size`, then spgp::Model::validate() per joint (sizes, finite values, positive
/// scales and variances, triangular factors). Returns the reason of the first failure, or
/// nullopt when `out` holds a usable model. Not real-time (allocates).
std::optional<std::string> convert_model(const exo::IntentModel& sample,
                                         const spgp::FeatureSet& features,
                                         std::array<spgp::Model, kJoints>& out);

class GaitPhaseService final : public service::Service {
 public:
  void load_config(const config::Node& root,
                   const std::map<std::string, std::string>& options) override;
  void configure(service::Context& ctx) override;
  service::LoopSpec loop_spec() const override;
  /// Real-time: switches to a newly loaded model bank, then processes every queued SensorFrame.
  std::int64_t update(std::int64_t now_ns) noexcept override;
  /// Status thread: takes and validates IntentModel samples, sets the status message.
  void report() override;
  void shutdown() noexcept override;

 private:
  using Bank = std::array<spgp::Predictor, kJoints>;
  static constexpr int kNoBank = -1;
  /// Real-time: false (counted, logged through the ring) for a frame that must not be used: a
  /// non-finite q, qd or cuff force, a non-positive stamp, or a seq that repeats or goes back by
  /// at most kSeqRestartGap (core/seq.hpp; more is a restart of exo_can_io's count, taken).
  bool accept(const exo::SensorFrame& frame) noexcept;
  void process(const exo::SensorFrame& frame) noexcept;
  void take_models();

  GaitPhaseConfig config_;
  std::shared_ptr<spdlog::logger> logger_;
  service::StatusBoard* status_ = nullptr;
  logging::RtLog* rt_log_ = nullptr;

  std::unique_ptr<gait::PhaseEstimator> estimator_;
  std::unique_ptr<dds::Participant> learner_participant_;  // with `learner_dds:` only
  std::unique_ptr<dds::RtReader<exo::SensorFramePubSubType>> frame_reader_;
  std::unique_ptr<dds::RtWriter<exo::GaitPhasePubSubType>> phase_writer_;
  std::unique_ptr<dds::RtWriter<exo::IntentEstimatePubSubType>> intent_writer_;
  std::unique_ptr<dds::Reader<exo::IntentModelPubSubType>> model_reader_;

  // Model banks (see file comment). `bank_model_id_[b]` is written with bank b.
  std::array<std::unique_ptr<Bank>, 2> banks_;
  std::array<std::uint32_t, 2> bank_model_id_{};
  std::atomic<int> requested_bank_{kNoBank};     // written by the status thread
  std::atomic<int> acknowledged_bank_{kNoBank};  // written by the real-time thread
  int current_bank_ = kNoBank;                   // real-time thread only

  // Status thread only.
  exo::IntentModel model_sample_;
  std::array<spgp::Model, kJoints> models_;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint32_t last_model_id_ = 0;

  // Real-time thread only.
  exo::SensorFrame frame_;
  exo::GaitPhase phase_;
  exo::IntentEstimate intent_;
  spgp::FeatureFrame features_prev_;
  bool have_prev_ = false;
  std::uint64_t heel_strikes_ = 0;
  bool have_seq_ = false;
  std::uint64_t last_seq_ = 0;  // of the last frame processed
  std::uint64_t rejected_frames_ = 0;
  std::uint64_t stale_frames_ = 0;
  std::uint64_t seq_restarts_ = 0;
  std::atomic<std::uint8_t> gait_state_{0};  // gait::GaitState, read by report()

  struct Counters {
    std::atomic<std::uint64_t>* frames = nullptr;
    std::atomic<std::uint64_t>* heel_strikes = nullptr;
    std::atomic<std::uint64_t>* missed_heel_strikes = nullptr;
    std::atomic<std::uint64_t>* rejected_periods = nullptr;
    std::atomic<std::uint64_t>* bad_stamps = nullptr;
    std::atomic<std::uint64_t>* models_accepted = nullptr;
    std::atomic<std::uint64_t>* models_rejected = nullptr;
    std::atomic<std::uint64_t>* rejected_frames = nullptr;  ///< non-finite values: not used
    std::atomic<std::uint64_t>* stale_frames = nullptr;     ///< seq repeated or going back
    std::atomic<std::uint64_t>* seq_restarts = nullptr;     ///< seq started again lower
  } counters_;
};

}  // namespace exo::gait_phase
