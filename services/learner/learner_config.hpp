#pragma once
/// Settings of exo_learner: the `learner:` section, and the trajectory service's `motion:`
/// section (from this file or from the file `learner.motion_file` names), so that the learner
/// sizes its parameter vector and clips its proposals with exactly the bounds exo_trajectory
/// enforces. Parsed once in load_config(); not real-time.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "config/config.hpp"
#include "core/joints.hpp"
#include "learning/policy_learner.hpp"
#include "learning/spgp/features.hpp"
#include "learning/spgp/train.hpp"
#include "motion/motion_config.hpp"
#include "motion/policy.hpp"

namespace exo::learner {

/// The SPGP intent model the learner trains from CycleRecords (`learner.intent:`).
struct IntentConfig {
  bool enabled = true;
  /// Inputs of the model; must equal exo_gait_phase's `gait_phase.features` (an IntentModel
  /// whose input_dim differs is refused there). prev_velocity is refused: a CycleRecord has no
  /// joint velocity.
  spgp::FeatureSet features;
  std::size_t window_points = 2000;     ///< newest (x, y) pairs kept per joint
  std::size_t min_points = 200;         ///< pairs per joint before the first training
  std::size_t train_every_cycles = 20;  ///< new leg cycles between two trainings
  spgp::TrainingOptions training;       ///< `training:` (num_inducing, max_iterations, ...)
};

/// Everything exo_learner reads besides the common sections.
struct LearnerServiceConfig {
  motion::MotionConfig motion;
  std::string motion_source = "<defaults>";            ///< where `motion:` was read, for the log
  learning::PolicyLearnerConfig learning;              ///< sizes and bounds from `motion`
  bool explore = true;                                 ///< false: publish the mean only, no updates
  JointVector initial_goal_rad = JointVector::Zero();  ///< goals of the flat starting policy
  /// The policy learning starts from (shape weights and goals; gains start at kp_initial):
  /// `learner.start_policy: trajectory` (the default with a motion_file) takes the one
  /// exo_trajectory starts with from that file (the pilot's persisted policy, else its
  /// default: imitation of the gait profile), so that learning does not begin by replacing the
  /// pilot's gait with a flat trajectory; `flat` (the default without one): shape 0 and
  /// initial_goal_rad. nullopt = flat.
  std::optional<motion::Policy> start_policy;
  std::string start_source = "flat";  ///< where start_policy came from, for the log
  bool time_structure = true;         ///< pass basis activations to PI^2-style updaters
  /// A proposal that has not come back after this many further cycles of its leg is taken as
  /// never run (superseded before its heel strike) and proposed again.
  std::size_t lost_after_cycles = 4;
  std::size_t policy_history = 64;  ///< published policies remembered for matching records
  std::string checkpoint_file;      ///< "" = no checkpoints (and no resume)
  std::string progress_file;        ///< JSON lines, one per update; "" = none
  IntentConfig intent;

  /// Reads `learner:` and `motion:` (or learner.motion_file) of `root`.
  /// Throws config::ConfigError naming the key.
  static LearnerServiceConfig from_config(const config::Node& root);
};

/// The bounds and sizes of `motion` as the policy learner takes them.
learning::PolicyLimits limits_of(const motion::MotionConfig& motion);

}  // namespace exo::learner
