#pragma once
// A toy "trajectory service + pilot" for the learner's tests (unit and process tests): for the
// policy a leg ran, one resampled gait cycle where the planned angle is goal + the normalised
// shape basis times the shape weights, the stiffness the gain schedule, and the pilot's intent
// (and measured angle) a fixed sine per joint. The cost of Eq. 26-27 with via points then
// falls as the policy learns to track the sine with low gains.

#include <cmath>
#include <cstdint>
#include <numbers>

#include "core/joints.hpp"
#include "learning/cost.hpp"
#include "motion/basis.hpp"
#include "motion/motion_config.hpp"
#include "motion/policy.hpp"

namespace exo::learner::testing {

/// The pilot's intended angle of joint j at phase phi [rad].
inline double target_rad(std::size_t j, double phase_rad) {
  return 0.25 * std::sin(phase_rad + 0.7 * static_cast<double>(j)) + 0.05;
}

/// One cycle of `leg` under `policy` (the weights as applied, noise included).
inline learning::GaitCycle toy_cycle(const motion::MotionConfig& motion,
                                     const motion::Policy& policy, std::uint8_t leg) {
  const motion::VonMisesBasis shape = motion.shape_basis.make();
  const motion::VonMisesBasis gain = motion.gain_basis.make();
  learning::GaitCycle c;
  c.leg = leg;
  const int n = motion.recorder.points;
  c.points.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    learning::GaitPoint& p = c.points[static_cast<std::size_t>(i)];
    p.phase_rad = 2.0 * std::numbers::pi * static_cast<double>(i) / static_cast<double>(n - 1);
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto jj = static_cast<Eigen::Index>(j);
      const motion::JointPolicy& jp = policy.joints[j];
      const double qd = jp.goal_rad + shape.weighted_sum(p.phase_rad, jp.shape_weights);
      const double target = target_rad(j, p.phase_rad);
      p.q_d_rad[jj] = qd;
      p.q_intent_rad[jj] = target;
      p.q_rad[jj] = target;
      p.force_n[jj] = 20.0 * (qd - target);
      p.kp_nm_per_rad[jj] = gain.weighted_sum(p.phase_rad, jp.gain_weights);
      p.qdd_d_rad_s2[jj] = 0.0;
    }
  }
  return c;
}

}  // namespace exo::learner::testing
