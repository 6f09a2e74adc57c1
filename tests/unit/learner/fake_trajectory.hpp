#pragma once
// The trajectory service as the learner's tests need it (planner and offline training): the
// newest valid Policy applied at each leg's heel strike through motion::PolicySwitch, and the
// toy walker's cycle of the policy that ran.

#include <cstdint>
#include <optional>
#include <string>

#include "config/config.hpp"

#include "learner_config.hpp"
#include "motion/policy.hpp"
#include "motion/policy_switch.hpp"
#include "rollout_planner.hpp"
#include "toy_walker.hpp"

namespace exo::learner::testing {

/// The toy walker's motion section (6 shape and 4 gain basis functions, 40 points a cycle).
inline constexpr const char* kToyMotionYaml = R"(motion:
  shape_basis: {count: 6}
  gain_basis: {count: 4}
  gains: {kp_min_nm_per_rad: 10.0, kp_max_nm_per_rad: 120.0, kp_initial_nm_per_rad: 50.0}
  bounds: {shape_weight_max_abs: 2.0, goal_min_rad: [-0.4, -0.1, -0.4, -0.1],
           goal_max_rad: [0.6, 0.8, 0.6, 0.8]}
  recorder: {points: 40}
)";

/// The cost of Eq. 26-27 the toy walker's tests learn with (gain, via points against the
/// intent, per leg), as `learner.learning.cost:` (indented for that place).
inline constexpr const char* kToyCostYaml = R"(    cost:
      w_gain: 1.0e-3
      w_acc: 0.0
      w_via: 20.0
      w_terminal: 0.0
      joints: leg
      via_points: [{phase_rad: 0.5}, {phase_rad: 1.6}, {phase_rad: 2.7}, {phase_rad: 3.8},
                   {phase_rad: 4.9}, {phase_rad: 5.9}]
)";

/// The learner's configuration from a YAML text (every key read: an unknown one throws).
inline LearnerServiceConfig config_from_yaml(const std::string& yaml) {
  const config::Document doc = config::Document::from_string(yaml, "test.yaml");
  LearnerServiceConfig c = LearnerServiceConfig::from_config(doc.root());
  doc.finish();
  return c;
}

// The trajectory service as far as the learner can tell: the newest valid Policy is applied at
// each leg's heel strike; a rollout runs one cycle, then the leg reverts to its mean.
struct FakeTrajectory {
  const LearnerServiceConfig& config;
  motion::PolicyValidator validator{config.motion};
  motion::PolicySwitch sw{motion::flat_policy(config.motion, config.initial_goal_rad),
                          motion::AfterRollout::kMean};
  std::size_t next_leg = 0;
  std::uint64_t rejected = 0;

  void offer(const std::optional<motion::Policy>& p) {
    if (!p) return;
    if (!validator.check(*p).ok()) {
      ++rejected;
      return;
    }
    sw.offer(*p);
  }
  // The next heel strike (legs alternate): the record of the cycle that ended, then the switch.
  RecordInput heel_strike() {
    const std::size_t leg = next_leg;
    next_leg ^= 1u;
    const motion::Policy& active = sw.active(static_cast<Leg>(leg));
    RecordInput r;
    r.policy_id = active.policy_id;
    r.rollout_id = active.rollout_id;
    r.leg = static_cast<std::uint8_t>(leg);
    r.cycle = toy_cycle(config.motion, active, r.leg);
    (void)sw.on_cycle_boundary(static_cast<Leg>(leg));
    return r;
  }
};

}  // namespace exo::learner::testing
