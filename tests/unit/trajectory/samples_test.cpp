// Conversions between exo_trajectory's DDS samples and the motion library's plain structs.

#include "samples.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "motion/motion_config.hpp"

namespace exo::trajectory {
namespace {

motion::Policy exploring_policy() {
  motion::MotionConfig config;
  JointVector goals;
  goals << 0.1, 0.3, -0.05, 0.25;
  motion::Policy p = motion::flat_policy(config, goals);
  p.policy_id = 17;
  p.rollout_id = 4;
  p.update_count = 9;
  p.exploring = true;
  for (std::size_t j = 0; j < kJoints; ++j) {
    motion::JointPolicy& jp = p.joints[j];
    for (Eigen::Index k = 0; k < jp.shape_weights.size(); ++k) {
      jp.shape_weights[k] = 0.01 * static_cast<double>(k) - 0.1 * static_cast<double>(j);
    }
    jp.shape_noise = motion::BasisVector::Constant(jp.shape_weights.size(), 1.0 / 3.0);
    jp.gain_noise = motion::BasisVector::Constant(jp.gain_weights.size(), -2.5);
    jp.goal_noise_rad = 0.01 * static_cast<double>(j);
  }
  return p;
}

TEST(TrajectorySamples, PolicyRoundTripsExactly) {
  const motion::Policy p = exploring_policy();
  exo::Policy sample;
  to_policy_sample(p, sample);
  EXPECT_EQ(sample.joints()[2].shape_weights().size(), 25u);
  motion::Policy back;
  ASSERT_TRUE(from_policy_sample(sample, back));
  EXPECT_EQ(back.policy_id, 17u);
  EXPECT_EQ(back.rollout_id, 4u);
  EXPECT_EQ(back.update_count, 9u);
  EXPECT_TRUE(back.exploring);
  for (std::size_t j = 0; j < kJoints; ++j) {
    EXPECT_EQ(back.joints[j].shape_weights, p.joints[j].shape_weights);
    EXPECT_EQ(back.joints[j].gain_weights, p.joints[j].gain_weights);
    EXPECT_EQ(back.joints[j].shape_noise, p.joints[j].shape_noise);
    EXPECT_EQ(back.joints[j].gain_noise, p.joints[j].gain_noise);
    EXPECT_EQ(back.joints[j].goal_rad, p.joints[j].goal_rad);
    EXPECT_EQ(back.joints[j].goal_noise_rad, p.joints[j].goal_noise_rad);
  }
}

TEST(TrajectorySamples, PolicyWithMoreWeightsThanTheBasisBoundIsRefused) {
  exo::Policy sample;
  to_policy_sample(exploring_policy(), sample);
  sample.joints()[3].gain_weights().assign(motion::kMaxBasis + 1, 50.0);
  motion::Policy out;
  std::string why;
  EXPECT_FALSE(from_policy_sample(sample, out, &why));
  EXPECT_NE(why.find("left_knee"), std::string::npos) << why;
}

TEST(TrajectorySamples, DesiredTrajectoryCarriesPerLegIds) {
  motion::DesiredSample d;
  d.seq = 1234;
  d.source_stamp_ns = 99;
  d.q_d_rad << 1, 2, 3, 4;
  d.kp_nm_per_rad << 10, 20, 30, 40;
  d.policy_id = {5, 6};
  d.rollout_id = {0, 7};
  exo::DesiredTrajectory out;
  to_desired_trajectory(d, out);
  EXPECT_EQ(out.seq(), 1234u);
  EXPECT_EQ(out.source_stamp_ns(), 99);
  EXPECT_EQ(out.q_d_rad()[3], 4.0);
  EXPECT_EQ(out.kp_nm_per_rad()[1], 20.0);
  EXPECT_EQ(out.policy_id()[0], 5u);
  EXPECT_EQ(out.policy_id()[1], 6u);
  EXPECT_EQ(out.rollout_id()[0], 0u);
  EXPECT_EQ(out.rollout_id()[1], 7u);
}

TEST(TrajectorySamples, CycleRecordHasTheValidPointsOnly) {
  auto cycle = std::make_unique<motion::CycleData>();
  cycle->policy_id = 3;
  cycle->rollout_id = 2;
  cycle->leg = 1;
  cycle->first_seq = 100;
  cycle->last_seq = 1199;
  cycle->point_count = 7;
  cycle->points[6].phase_rad = 6.0;
  cycle->points[6].kp_nm_per_rad << 1, 2, 3, 4;
  cycle->points[7].phase_rad = 99.0;  // beyond point_count: not published
  exo::CycleRecord r;
  to_cycle_record(*cycle, r);
  ASSERT_EQ(r.points().size(), 7u);
  EXPECT_EQ(r.points()[6].phase_rad(), 6.0);
  EXPECT_EQ(r.points()[6].kp_nm_per_rad()[2], 3.0);
  EXPECT_EQ(r.leg(), 1);
  EXPECT_EQ(r.first_seq(), 100u);
  EXPECT_EQ(r.rollout_id(), 2u);
}

TEST(TrajectorySamples, GaitStateMaps) {
  exo::GaitPhase g;
  g.state(exo::GAIT_LOST);
  g.heel_strike_mask(2);
  g.phase_rad({0.1, 0.2, 0.3, 0.4});
  motion::GaitSample s;
  to_gait_sample(g, s);
  EXPECT_EQ(s.state, motion::GaitState::kLost);
  EXPECT_EQ(s.heel_strike_mask, 2);
  EXPECT_EQ(s.phase_rad[2], 0.3);
  g.state(exo::GAIT_WALKING);
  to_gait_sample(g, s);
  EXPECT_EQ(s.state, motion::GaitState::kWalking);
}

}  // namespace
}  // namespace exo::trajectory
