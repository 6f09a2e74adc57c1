#pragma once
/// The learner's bookkeeping between the Policy it publishes and the CycleRecords that come
/// back, without DDS (so it is unit-tested in-process).
///
/// One PolicyLearner per leg: a CycleRecord is one gait cycle of one leg, and its cost (Eq.
/// 26-27, `cost.joints: leg`) depends only on that leg's joints, so each leg's shape, gain and
/// goal parameters are one search whose rollouts are that leg's cycles. A published Policy
/// carries, for each leg, that leg's current rollout (or its mean).
///
/// Pipelining (docs/learning.md, "exo_learner"): exo_trajectory applies the newest Policy at
/// each leg's heel strike, and the heel strike that ends a cycle (and publishes its record)
/// also starts the next one. So when a record of leg L arrives, leg L is already running the
/// rollout it was last sent; the planner then puts a fresh rollout for leg L into the next
/// Policy, keeping the other leg's rollout (still waiting for its heel strike). Every leg cycle
/// then runs a new rollout. A rollout that has not come back after `lost_after_cycles` further
/// records of its leg never ran (superseded) and is withdrawn, so its slot is proposed again.
///
/// Matching: every published Policy gets a new policy_id (never reused, it survives restarts
/// through the checkpoint) and, when it carries a rollout, a new rollout_id. A record is used
/// only if its policy_id is one the planner published (the last `policy_history`) and its
/// rollout_id is the one sent with it; otherwise it is discarded and counted. rollout_id 0 with
/// a known policy_id is the mean the trajectory service ran after a rollout's one cycle
/// (motion::PolicySwitch): counted, not a rollout.
///
/// Bounds: every Policy is checked with motion::PolicyValidator built from the trajectory
/// service's motion configuration before it is returned; one that fails is never returned.
/// Not real-time safe; single-threaded use.

#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <vector>

#include "learner_config.hpp"
#include "learning/policy_learner.hpp"
#include "motion/policy.hpp"

namespace exo::learner {

/// A CycleRecord as the planner needs it.
struct RecordInput {
  std::uint32_t policy_id = 0;
  std::uint32_t rollout_id = 0;
  std::uint8_t leg = 0;  ///< 0 right, 1 left
  learning::GaitCycle cycle;
};

/// What became of a record.
enum class RecordVerdict {
  kAccepted,         ///< a rollout's cost, stored in its leg's batch
  kUpdated,          ///< stored, and the leg's distribution was updated
  kMeanCycle,        ///< a cycle of a mean (no rollout for this leg, or rollout_id 0)
  kUnknownPolicy,    ///< policy_id is not one this learner sent (or too old): discarded
  kRolloutMismatch,  ///< rollout_id differs from the one sent with policy_id: discarded
  kStale,            ///< the rollout was already costed, withdrawn or its batch is over
  kBadCycle,         ///< bad leg, a non-finite value, not motion.recorder.points points, or
                     ///< a non-finite cost
};

const char* verdict_name(RecordVerdict v);

/// One update of a leg's shape/gain distribution, for the progress line and the JSON log.
struct UpdateSummary {
  std::uint64_t update = 0;  ///< updates of both legs so far (this one included)
  std::size_t leg = 0;
  std::uint64_t leg_update = 0;        ///< updates of this leg so far
  double mean_cost = 0.0;              ///< cost of the mean's rollout in this batch (NaN: none)
  double batch_cost = 0.0;             ///< average cost of the batch's exploring rollouts
  double best_cost = 0.0;              ///< cheapest rollout of this leg so far
  double sigma = 0.0;                  ///< step size after the update
  double exploration_shape_rad = 0.0;  ///< RMS std of the shape weights after the update
  double exploration_gain_nm_per_rad = 0.0;  ///< RMS std of the gain weights after the update
  std::uint64_t goal_updates = 0;            ///< goal updates of this leg so far
};

/// Result of on_record().
struct RecordOutcome {
  RecordVerdict verdict = RecordVerdict::kBadCycle;
  double total_cost = 0.0;              ///< when accepted or updated
  std::optional<UpdateSummary> update;  ///< when the leg's distribution was updated
  bool goal_updated = false;
  std::optional<motion::Policy> policy;  ///< the Policy to publish now (validated)
};

/// Counters (all records, since the learning state began).
struct PlannerCounters {
  std::uint64_t records = 0;
  std::uint64_t accepted = 0;  ///< rollouts costed (kAccepted + kUpdated)
  std::uint64_t mean_cycles = 0;
  std::uint64_t unknown_policy = 0;
  std::uint64_t rollout_mismatch = 0;
  std::uint64_t stale = 0;
  std::uint64_t bad_cycles = 0;
  std::uint64_t lost = 0;  ///< rollouts withdrawn as never run
  std::uint64_t policies_published = 0;
  std::uint64_t policies_refused = 0;  ///< failed PolicyValidator (a bug if ever non-zero)
  bool operator==(const PlannerCounters&) const = default;
};

/// What a checkpoint stores of the planner.
struct PlannerState {
  std::array<std::optional<learning::LearningState>, kLegs> legs;
  std::uint32_t next_policy_id = 1;
  std::uint32_t next_rollout_id = 1;
  PlannerCounters counters;
};

class RolloutPlanner {
 public:
  /// Fresh learning state. Throws std::invalid_argument if the configuration does not fit.
  explicit RolloutPlanner(const LearnerServiceConfig& config);
  /// Resumes from a checkpoint; throws std::invalid_argument if it does not fit the config.
  RolloutPlanner(const LearnerServiceConfig& config, PlannerState state);

  /// The first Policy to publish (a rollout for each learned leg, or the mean when exploration
  /// is off). nullopt only if validation refused it (counted).
  std::optional<motion::Policy> start();
  /// Takes one CycleRecord; with exploration on, returns the next Policy to publish.
  RecordOutcome on_record(const RecordInput& record);

  /// The current mean policy of both legs (exploration off), validated by the caller.
  motion::Policy mean_policy() const;
  PlannerState state() const;
  const PlannerCounters& counters() const { return counters_; }
  std::uint64_t updates() const;
  /// The learner of a leg; nullptr when none of its joints is learned.
  const learning::PolicyLearner* leg_learner(std::size_t leg) const;
  const motion::PolicyValidator& validator() const { return validator_; }
  /// Joints a leg learner learns (the configured joints of that leg).
  static learning::PolicyLearnerConfig leg_config(const learning::PolicyLearnerConfig& all,
                                                  std::size_t leg);

 private:
  struct Slot {
    std::uint64_t proposal_id = 0;  ///< 0: the leg runs its mean (no rollout)
    std::uint64_t goal_id = 0;
    bool mean_rollout = false;  ///< the rollout is the learner's mean (exploring = false)
    learning::PolicyProposal proposal;
  };
  struct Sent {
    std::uint32_t policy_id = 0;
    std::uint32_t rollout_id = 0;
    std::array<Slot, kLegs> legs;  ///< proposals only (theta not kept)
  };
  struct Waiting {
    std::uint64_t proposal_id = 0;
    std::uint64_t leg_records_at_send = 0;
  };
  struct Leg {
    std::optional<learning::PolicyLearner> learner;
    Slot slot;
    std::vector<Waiting> waiting;
    std::uint64_t records = 0;
    double batch_cost_sum = 0.0;
    std::size_t batch_cost_count = 0;
    double batch_mean_cost = 0.0;
    bool have_mean_cost = false;
  };

  void init_legs(const std::array<std::optional<learning::LearningState>, kLegs>* states);
  void advance(std::size_t leg);
  std::optional<motion::Policy> publish();
  /// The policy joints that are not learned run, and the frame of every proposal: the start
  /// policy (config) or the flat policy.
  motion::Policy base_policy() const;
  motion::Policy build(bool exploring) const;
  void fill_joint(std::size_t joint, const learning::PolicyProposal& p, bool exploring,
                  motion::JointPolicy& out) const;
  UpdateSummary summarise(std::size_t leg);

  LearnerServiceConfig config_;
  motion::PolicyValidator validator_;
  std::optional<learning::PolicyActivations> activations_;
  std::array<Leg, kLegs> legs_;
  std::deque<Sent> sent_;
  std::uint32_t next_policy_id_ = 1;
  std::uint32_t next_rollout_id_ = 1;
  PlannerCounters counters_;
};

/// Nominal activations over the recorder's resampled cycle (points evenly from phase 0 to
/// 2 pi): shape psi_k (amplitude r = 1) and gain psi_k, for the joints learned in `layout`.
learning::PolicyActivations nominal_activations(const motion::MotionConfig& motion,
                                                const learning::PolicyLayout& layout);

}  // namespace exo::learner
