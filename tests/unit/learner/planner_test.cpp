// RolloutPlanner: the learner's matching of CycleRecords to the policies it sent, the bounds of
// everything it publishes, and learning through the trajectory service's switching rules
// (motion::PolicySwitch), all without DDS.

#include "rollout_planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "fake_trajectory.hpp"
#include "motion/policy_switch.hpp"
#include "toy_walker.hpp"

namespace exo::learner {
namespace {

const std::string kYaml = std::string(testing::kToyMotionYaml) + R"(
learner:
  learning:
    seed: 7
    sigma: 1.0
    cycles_per_sequence: 2
    exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0, goal_rad: 0.03}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 8}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 3}
)" + std::string(testing::kToyCostYaml) +
                          R"(  intent: {enabled: false}
)";

LearnerServiceConfig make_config(const std::string& yaml = kYaml) {
  return testing::config_from_yaml(yaml);
}

TEST(RolloutPlanner, LearnsThroughTheTrajectorySwitchingAndTheCostFalls) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  testing::FakeTrajectory traj{config};
  traj.offer(planner.start());
  std::vector<UpdateSummary> updates;
  for (int i = 0; i < 1200; ++i) {
    const RecordOutcome o = planner.on_record(traj.heel_strike());
    if (o.update) updates.push_back(*o.update);
    traj.offer(o.policy);
  }
  EXPECT_EQ(traj.rejected, 0u);
  EXPECT_EQ(planner.counters().policies_refused, 0u);
  ASSERT_GE(updates.size(), 40u);
  // One fresh rollout per leg cycle, apart from the cycles while a batch's last rollouts run.
  EXPECT_GT(planner.counters().accepted, 1200u * 3 / 4);
  EXPECT_EQ(planner.counters().rollout_mismatch, 0u);
  double first = 0.0;
  double last = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    first += updates[i].mean_cost;
    last += updates[updates.size() - 1 - i].mean_cost;
  }
  EXPECT_LT(last, 0.5 * first) << "first " << first / 4 << " last " << last / 4;
  EXPECT_EQ(updates.back().update, planner.updates());
}

TEST(RolloutPlanner, DiscardsAndCountsRecordsWhoseIdsDoNotMatchWhatItSent) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  const std::optional<motion::Policy> sent = planner.start();
  ASSERT_TRUE(sent.has_value());
  ASSERT_TRUE(sent->exploring);
  ASSERT_NE(sent->rollout_id, 0u);

  RecordInput r;
  r.leg = 0;
  r.cycle = testing::toy_cycle(config.motion, *sent, 0);

  r.policy_id = sent->policy_id + 1000;  // never sent
  r.rollout_id = sent->rollout_id;
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kUnknownPolicy);
  r.policy_id = 0;  // the trajectory service's built-in default
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kUnknownPolicy);
  r.policy_id = sent->policy_id;
  r.rollout_id = sent->rollout_id + 1;  // right policy, wrong rollout
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kRolloutMismatch);
  r.rollout_id = 0;  // the mean the trajectory service reverted to: not a rollout
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kMeanCycle);
  EXPECT_EQ(planner.counters().unknown_policy, 2u);
  EXPECT_EQ(planner.counters().rollout_mismatch, 1u);
  EXPECT_EQ(planner.counters().mean_cycles, 1u);
  EXPECT_EQ(planner.counters().accepted, 0u);

  r.rollout_id = sent->rollout_id;  // the real one: its cost counts, once
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kAccepted);
  EXPECT_EQ(planner.on_record(r).verdict, RecordVerdict::kStale);
  EXPECT_EQ(planner.counters().accepted, 1u);
  EXPECT_EQ(planner.counters().stale, 1u);
}

TEST(RolloutPlanner, NeverPublishesAPolicyOutsideTheTrajectoryBounds) {
  // Exploration far wider than the box: most samples must be clipped, none may leave it.
  std::string yaml = kYaml;
  const std::string from = "exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0, goal_rad: 0.03}";
  yaml.replace(yaml.find(from), from.size(),
               "exploration: {shape_rad: 5.0, gain_nm_per_rad: 500.0, goal_rad: 3.0}");
  const LearnerServiceConfig config = make_config(yaml);
  RolloutPlanner planner(config);
  const motion::PolicyValidator validator(config.motion);
  testing::FakeTrajectory traj{config};
  std::optional<motion::Policy> p = planner.start();
  std::size_t checked = 0;
  for (int i = 0; i < 600; ++i) {
    ASSERT_TRUE(p.has_value());
    const motion::PolicyCheck check = validator.check(*p);
    ASSERT_TRUE(check.ok()) << "policy " << p->policy_id << ": " << motion::to_string(check);
    ++checked;
    traj.offer(p);
    p = planner.on_record(traj.heel_strike()).policy;
  }
  const motion::PolicyCheck mean = validator.check(planner.mean_policy());
  EXPECT_TRUE(mean.ok()) << motion::to_string(mean);
  EXPECT_EQ(checked, 600u);
  EXPECT_EQ(planner.counters().policies_refused, 0u);
  EXPECT_GT(planner.updates(), 10u);
  const learning::PolicyLearner* right = planner.leg_learner(0);
  ASSERT_NE(right, nullptr);
  EXPECT_GT(right->shape_gain().state().bounds.clipped_samples, 0u);
}

TEST(RolloutPlanner, WithdrawsARolloutThatNeverRanAndProposesItAgain) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  std::optional<motion::Policy> first = planner.start();
  ASSERT_TRUE(first.has_value());
  const learning::PolicyLearner* right = planner.leg_learner(0);
  ASSERT_NE(right, nullptr);
  // The right leg keeps reporting the built-in default: none of the rollouts sent ever runs.
  RecordInput r;
  r.leg = 0;
  r.policy_id = 0;
  r.cycle = testing::toy_cycle(config.motion, *first, 0);
  for (int i = 0; i < 40; ++i) (void)planner.on_record(r);
  EXPECT_GT(planner.counters().lost, 0u);
  // Lost rollouts are proposed again, so the batch never runs dry.
  EXPECT_LE(right->shape_gain().outstanding(), config.lost_after_cycles + 2);
  EXPECT_EQ(right->shape_gain().updates(), 0u);
}

TEST(RolloutPlanner, WithExplorationOffPublishesTheMeanOnceAndNeverUpdates) {
  std::string yaml = kYaml;
  yaml.replace(yaml.find("learner:\n"), 9, "learner:\n  explore: false\n");
  const LearnerServiceConfig config = make_config(yaml);
  RolloutPlanner planner(config);
  const std::optional<motion::Policy> p = planner.start();
  ASSERT_TRUE(p.has_value());
  EXPECT_FALSE(p->exploring);
  EXPECT_EQ(p->rollout_id, 0u);
  RecordInput r;
  r.policy_id = p->policy_id;
  r.rollout_id = 0;
  r.cycle = testing::toy_cycle(config.motion, *p, 0);
  const RecordOutcome o = planner.on_record(r);
  EXPECT_EQ(o.verdict, RecordVerdict::kMeanCycle);
  EXPECT_FALSE(o.policy.has_value());
  EXPECT_EQ(planner.updates(), 0u);
}

TEST(RolloutPlanner, LegWithoutLearnedJointsRunsTheFlatPolicy) {
  std::string yaml = kYaml;
  yaml.replace(yaml.find("    seed: 7\n"), 11, "    seed: 7\n    joints: [left_hip, left_knee]\n");
  const LearnerServiceConfig config = make_config(yaml);
  RolloutPlanner planner(config);
  EXPECT_EQ(planner.leg_learner(0), nullptr);
  ASSERT_NE(planner.leg_learner(1), nullptr);
  const std::optional<motion::Policy> p = planner.start();
  ASSERT_TRUE(p.has_value());
  for (std::size_t j = 0; j < 2; ++j) {
    EXPECT_TRUE(p->joints[j].shape_weights.isZero());
    EXPECT_TRUE(p->joints[j].shape_noise.isZero());
    EXPECT_DOUBLE_EQ(p->joints[j].gain_weights[0], 50.0);
  }
}

}  // namespace
}  // namespace exo::learner
