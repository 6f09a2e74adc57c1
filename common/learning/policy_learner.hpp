#pragma once
/// Learning of the exoskeleton's RMP policy (paper Section 4.2): shape and gain weights are
/// learned per gait-cycle rollout (Eq. 23-24); the goals g (one per joint) by a second, slower
/// search whose rollouts are sequences of cycles, costed by the sequence's total cost.
///
/// Reading of Section 4.2 (docs/learning.md, "Goal learning"): a goal sample is held constant
/// for `cycles_per_sequence` cycles, during which the shape/gain learner keeps learning
/// cycle by cycle ("when the learning of shape parameter is implemented, the goal should be
/// kept constant"); the sum of those cycles' total costs is the goal rollout's cost ("we
/// update the goal using the total trajectory cost ... the probability is only computed at the
/// first start moment": one probability per sequence, no time structure). The goal search
/// updates after its own K sequences. Eq. 25's smoothing of g toward the new goal belongs to
/// the trajectory generator, which receives the goal.
/// Not real-time safe (allocates); single-threaded use.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "config/config.hpp"
#include "core/joints.hpp"
#include "learning/bounds.hpp"
#include "learning/cost.hpp"
#include "learning/learner.hpp"

namespace exo::learning {

/// Where each joint's weights sit in theta: for every learned joint in joint order, its
/// n_shape() shape weights, then its n_gain() gain weights.
struct PolicyLayout {
  std::size_t n_basis = 10;  ///< shape basis functions per joint (<= 64, the Policy topic's bound)
  /// Gain basis functions per joint (<= 64); 0 means the same as n_basis. exo_motion's
  /// shape_basis.count and gain_basis.count differ by default (25 and 10).
  std::size_t n_gain_basis = 0;
  std::array<bool, kJoints> learned{true, true, true, true};

  std::size_t n_shape() const { return n_basis; }
  std::size_t n_gain() const { return n_gain_basis == 0 ? n_basis : n_gain_basis; }
  std::size_t learned_count() const;
  Eigen::Index dim() const;  ///< (n_shape() + n_gain()) learned_count()
  /// Offset of joint j's shape (gain) weights in theta; -1 when j is not learned.
  Eigen::Index shape_offset(std::size_t joint) const;
  Eigen::Index gain_offset(std::size_t joint) const;
  /// Index of joint j in the goal vector (learned joints only); -1 when j is not learned.
  Eigen::Index goal_index(std::size_t joint) const;
};

/// Sizes and bounds that come from the trajectory service's configuration (exo_motion's
/// MotionConfig) when the learner reads them from there instead of its own `bounds:` keys.
struct PolicyLimits {
  std::size_t n_shape = 25;             ///< motion shape_basis.count
  std::size_t n_gain = 10;              ///< motion gain_basis.count
  double shape_max_abs_rad = 1000.0;    ///< motion bounds.shape_weight_max_abs
  double gain_min_nm_per_rad = 10.0;    ///< motion gains.kp_min_nm_per_rad
  double gain_max_nm_per_rad = 300.0;   ///< motion gains.kp_max_nm_per_rad
  double initial_gain_nm_per_rad = 50;  ///< motion gains.kp_initial_nm_per_rad
  JointVector goal_min_rad = JointVector::Constant(-1.5708);
  JointVector goal_max_rad = JointVector::Constant(1.5708);
};

/// Configuration of the policy learner (the `learning:` block of exo_learner's YAML).
struct PolicyLearnerConfig {
  PolicyLayout layout;
  LearnerConfig shape_gain;  ///< updater of shape and gain weights, one cycle a rollout
  bool learn_goal = true;
  LearnerConfig goal;  ///< updater of the goals, one sequence a rollout
  std::size_t cycles_per_sequence = 4;
  double sigma = 1.0;                        ///< initial step size of both searches
  double shape_exploration_rad = 0.05;       ///< initial std of a shape weight (times sigma)
  double gain_exploration_nm_per_rad = 5.0;  ///< initial std of a gain weight (times sigma)
  double goal_exploration_rad = 0.02;        ///< initial std of a goal (times sigma)
  double initial_gain_nm_per_rad = 50.0;     ///< start of every gain weight (paper Section 5.2)
  BoundsMode bounds_mode = BoundsMode::kClip;
  std::size_t max_resamples = 20;  ///< draws per proposal in BoundsMode::kResample
  double shape_min_rad = -1000.0;  ///< as exo_motion's shape_weight_max_abs default
  double shape_max_rad = 1000.0;
  double gain_min_nm_per_rad = 10.0;   ///< K_min: never below 10 (paper Section 5.2)
  double gain_max_nm_per_rad = 300.0;  ///< K_max: must equal the trajectory service's
  JointVector goal_min_rad = JointVector::Constant(-1.5708);  ///< per joint
  JointVector goal_max_rad = JointVector::Constant(1.5708);   ///< per joint
  double control_weight_shape = 0.0;                          ///< diag(R) entries of shape weights
  double control_weight_gain = 0.0;                           ///< diag(R) entries of gain weights
  CostConfig cost;
  std::uint64_t seed = 1;

  /// Keys in docs/learning.md. `bounds.gain_nm_per_rad` ([K_min, K_max]) is required, because
  /// it must match the trajectory service's limits; K_min below 10 is refused.
  /// Throws config::ConfigError.
  static PolicyLearnerConfig from_config(const config::Node& node);
  /// As above, but sizes, bounds and the initial gain are taken from `limits` (the trajectory
  /// service's motion configuration): the keys n_basis, n_gain_basis, initial_gain_nm_per_rad,
  /// bounds.shape_rad, bounds.gain_nm_per_rad, bounds.goal_min_rad and bounds.goal_max_rad are
  /// refused (one line naming the key), and `bounds:` is optional. Throws config::ConfigError.
  static PolicyLearnerConfig from_config(const config::Node& node, const PolicyLimits& limits);
};

/// Start of the policy: the RMP shape weights and goals the trajectory service starts from.
struct PolicyInit {
  std::array<Eigen::VectorXd, kJoints> shape_weights;  ///< n_basis each (learned joints)
  JointVector goal_rad = JointVector::Zero();
};

/// Basis activations over the resampled cycle per joint, for PI^2's time structure: rows are
/// the cycle's points, columns the n_basis basis functions (Eq. 17 for shape, Eq. 24's g_{t,K}
/// for gains). Without them PI^2 treats a cycle as one step.
struct PolicyActivations {
  std::array<Eigen::MatrixXd, kJoints> shape;
  std::array<Eigen::MatrixXd, kJoints> gain;
};

/// One policy to run for one gait cycle.
struct PolicyProposal {
  std::uint64_t id = 0;         ///< shape/gain proposal id; give it back to tell()
  std::uint64_t goal_id = 0;    ///< goal proposal in force; 0 when goals are not learned
  bool exploring = true;        ///< shape/gain include noise
  bool goal_exploring = false;  ///< the goal includes noise
  Eigen::VectorXd theta;        ///< shape and gain weights (PolicyLayout), inside the bounds
  Eigen::VectorXd noise;        ///< theta - mean
  JointVector goal_rad = JointVector::Zero();        ///< all four joints
  JointVector goal_noise_rad = JointVector::Zero();  ///< goal - goal mean
  std::uint64_t update_count = 0;                    ///< shape/gain updates so far
};

/// The whole learning state of exo_learner: what a checkpoint stores.
struct LearningState {
  LearnerState shape_gain;
  std::optional<LearnerState> goal;
  std::uint64_t cycles = 0;               ///< cycles accepted
  std::uint64_t goal_cycles_skipped = 0;  ///< accepted cycles that ran under a stale goal
};

/// Result of PolicyLearner::tell.
struct PolicyTellResult {
  TellStatus status = TellStatus::kUnknownId;
  bool goal_updated = false;
  double total_cost = 0.0;  ///< the cycle's total cost (0 unless accepted)
};

class PolicyLearner {
 public:
  /// Throws std::invalid_argument when `init` or `activations` do not fit the layout.
  PolicyLearner(PolicyLearnerConfig config, const PolicyInit& init,
                const std::optional<PolicyActivations>& activations = std::nullopt);
  /// Resumes from a checkpointed state; throws std::invalid_argument if it does not fit.
  PolicyLearner(PolicyLearnerConfig config, const PolicyInit& init,
                const std::optional<PolicyActivations>& activations, LearningState state);

  /// The policy for the next cycle; nullopt while the shape/gain batch waits for costs.
  [[nodiscard]] std::optional<PolicyProposal> propose();
  /// The mean policy (exploration off), inside the bounds.
  PolicyProposal mean_policy() const;
  /// Forgets an outstanding shape/gain proposal that will never come back (e.g. superseded
  /// before it ran); the same kind of rollout is proposed again. False if `id` is not
  /// outstanding. Not counted as a discard.
  bool withdraw(std::uint64_t id);
  /// Costs a finished cycle with Eq. 26-27 and hands it to the learners.
  [[nodiscard]] PolicyTellResult tell(std::uint64_t id, std::uint64_t goal_id,
                                      const GaitCycle& cycle);

  LearningState state() const;
  const Learner& shape_gain() const { return shape_gain_; }
  const Learner* goal() const { return goal_ ? &*goal_ : nullptr; }
  const PolicyLearnerConfig& config() const { return config_; }
  const GaitCycleCost& cost() const { return cost_; }

 private:
  static LearnerOptions shape_gain_options(const PolicyLearnerConfig& c,
                                           const std::optional<PolicyActivations>& a);
  static ParameterBounds shape_gain_bounds(const PolicyLearnerConfig& c);
  static ParameterBounds goal_bounds(const PolicyLearnerConfig& c);
  static Eigen::VectorXd control_weights(const PolicyLearnerConfig& c);
  JointVector full_goal(const Eigen::VectorXd& learned_goals) const;

  PolicyLearnerConfig config_;
  JointVector init_goal_;
  GaitCycleCost cost_;
  Learner shape_gain_;
  std::optional<Learner> goal_;
  std::optional<Proposal> goal_current_;
  std::size_t sequence_cycles_ = 0;
  double sequence_cost_ = 0.0;
  std::uint64_t cycles_ = 0;
  std::uint64_t goal_cycles_skipped_ = 0;
};

}  // namespace exo::learning
