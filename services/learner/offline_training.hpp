#pragma once
/// exo_learner --train-from RECORDING: learning from an exo_record file (docs/recording.md),
/// offline, into the learner's checkpoint, so that the online learner starts from it.
///
/// What a recording teaches (docs/learning.md, "Offline training from a recording"):
///   - the SPGP intent model: every CycleRecord's (q_{k-1}, F) -> q_k pairs go into the data
///     window (as online), and the model is fitted once to report how well it fits; the online
///     learner fits it again from the window at its start and publishes it.
///   - the shape and gain weights, per leg: each exploring rollout of the recording (a
///     CycleRecord whose policy_id and rollout_id a recorded Policy sent) is costed with this
///     configuration's cost (Eq. 26-27) and the mean is moved to the probability-weighted
///     average of the rollouts' parameters, with PI^2's probabilities over their total costs
///     (Eq. 21 with one time step, eliteness h of the configuration): one reward-weighted
///     update over every rollout of the recording, as PI^BB's mean update. The rollouts came
///     from the distributions of the recorded session, not from this learner's, so no
///     covariance or step size is estimated from them: the exploration stays as it was. The
///     average does not depend on the mean it starts from, so training twice on one recording
///     gives the same mean; and a start checkpoint whose best rollout is cheaper than every
///     recorded one (it learned past the recorded session) keeps its mean.
///   - goals are not learned offline (a goal's rollout is a sequence of cycles under one goal
///     proposal, which the records do not identify).
/// No DDS: the samples are decoded from the file with the IDL's type support.

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>

#include "learner_checkpoint.hpp"
#include "learner_config.hpp"

namespace exo::learner {

struct OfflineLegSummary {
  /// Cycles whose parameters a recorded Policy gives (its rollout, or with rollout_id 0 the
  /// mean it reverted to), costed: the samples of the average.
  std::size_t rollouts = 0;
  double best_cost = std::numeric_limits<double>::quiet_NaN();
  double median_cost = std::numeric_limits<double>::quiet_NaN();
  double worst_cost = std::numeric_limits<double>::quiet_NaN();
  double effective_rollouts = std::numeric_limits<double>::quiet_NaN();  ///< 1 / sum P_k^2
  double mean_shift = 0.0;  ///< || new mean - old mean || of the shape and gain weights
  bool updated = false;     ///< at least two rollouts: the mean was moved
  /// The start checkpoint's best rollout is cheaper than every recorded one: its mean stays.
  bool kept_checkpoint_mean = false;
};

struct OfflineSummary {
  std::string recording;
  std::uint64_t records = 0;        ///< records read from the file
  std::uint64_t cycle_records = 0;  ///< exo/CycleRecord samples
  std::uint64_t policies = 0;       ///< exo/Policy samples
  std::uint64_t other = 0;          ///< samples of other topics (ignored)
  std::uint64_t undecodable = 0;    ///< payloads that do not decode as their type
  std::uint64_t unmatched = 0;    ///< records of a rollout no recorded Policy sent (or another id)
  std::uint64_t mean_cycles = 0;  ///< records of a mean (rollout_id 0): intent data only
  std::uint64_t bad_cycles = 0;   ///< wrong leg or point count, or a non-finite cost
  std::array<OfflineLegSummary, kLegs> legs;
  std::size_t intent_points = 0;  ///< pairs per joint in the window (smallest joint)
  bool intent_trained = false;
  std::string intent_error;  ///< why the fit failed or did not run ("" when trained)
  std::array<double, kJoints> intent_rmse_rad{};
  double intent_seconds = 0.0;
  std::string damaged;  ///< the reader's note when the file ended in a cut record
};

struct OfflineResult {
  LearnerCheckpoint checkpoint;
  OfflineSummary summary;
};

/// Trains from the recording at `path`, starting from `start` (a checkpoint) or, when nullopt,
/// from the fresh state the configuration gives. Throws std::runtime_error naming the file when
/// it cannot be read, is no exo recording, holds no exo/CycleRecord, or records a topic under
/// another type; and when the result does not pass the trajectory service's validator (a bug).
OfflineResult train_from_recording(const LearnerServiceConfig& config,
                                   const std::optional<LearnerCheckpoint>& start,
                                   const std::string& path);

/// The summary as one JSON line (what exo_learner --train-from prints).
std::string summary_json(const OfflineSummary& s);

}  // namespace exo::learner
