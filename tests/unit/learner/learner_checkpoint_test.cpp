// exo_learner's checkpoint: exact round trip, resume at the same update count, refusal of
// damaged files.

#include "learner_checkpoint.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "config/config.hpp"
#include "fake_trajectory.hpp"
#include "motion/policy_switch.hpp"
#include "toy_walker.hpp"

namespace exo::learner {
namespace {

const char* kYaml = R"(
motion:
  shape_basis: {count: 5}
  gain_basis: {count: 3}
  recorder: {points: 30}
learner:
  learning:
    exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0, goal_rad: 0.03}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 5}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 3}
    cost: {via_points: [{phase_rad: 1.0}, {phase_rad: 3.0}, {phase_rad: 5.0}]}
  intent: {min_points: 50, training: {num_inducing: 10}}
)";

LearnerServiceConfig make_config() { return testing::config_from_yaml(kYaml); }

// Runs `records` heel strikes through a planner and an intent window.
void run(const LearnerServiceConfig& config, RolloutPlanner& planner, IntentData& data,
         int records) {
  motion::PolicySwitch sw(motion::flat_policy(config.motion, config.initial_goal_rad),
                          motion::AfterRollout::kMean);
  if (auto p = planner.start()) sw.offer(*p);
  for (int i = 0; i < records; ++i) {
    const auto leg = static_cast<std::uint8_t>(i % 2);
    const motion::Policy& active = sw.active(static_cast<Leg>(leg));
    RecordInput r{active.policy_id, active.rollout_id, leg,
                  testing::toy_cycle(config.motion, active, leg)};
    (void)sw.on_cycle_boundary(static_cast<Leg>(leg));
    const RecordOutcome o = planner.on_record(r);
    data.add_cycle(r.cycle);
    if (o.policy) sw.offer(*o.policy);
  }
}

LearnerCheckpoint snapshot(const LearnerServiceConfig& config, const RolloutPlanner& planner,
                           const IntentData& data) {
  LearnerCheckpoint c;
  c.planner = planner.state();
  c.window = data.window();
  c.window_dim = config.intent.features.size;
  c.model_id = 3;
  return c;
}

std::string temp_path(const std::string& name) {
  return "/tmp/exo_learner_ckpt_test_" + std::to_string(getpid()) + "_" + name;
}

TEST(LearnerCheckpoint, RoundTripIsExact) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  IntentData data(config.intent);
  run(config, planner, data, 77);
  ASSERT_GT(planner.updates(), 2u);
  const LearnerCheckpoint c = snapshot(config, planner, data);
  const std::string text = serialize_learner_checkpoint(c);
  auto back = parse_learner_checkpoint(text, "mem");
  ASSERT_TRUE(back.has_value()) << back.error().message;
  EXPECT_EQ(serialize_learner_checkpoint(back.value()), text);
  EXPECT_EQ(back->model_id, 3u);
  EXPECT_EQ(back->planner.counters, planner.counters());
  EXPECT_EQ(back->window[1].size(), data.window()[1].size());
}

TEST(LearnerCheckpoint, ResumedPlannerStartsAtTheSameUpdateCountWithNewIds) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  IntentData data(config.intent);
  run(config, planner, data, 60);
  const std::string path = temp_path("resume");
  ASSERT_FALSE(save_learner_checkpoint(path, snapshot(config, planner, data)).has_value());
  auto loaded = load_learner_checkpoint(path);
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  RolloutPlanner resumed(config, loaded->planner);
  EXPECT_EQ(resumed.updates(), planner.updates());
  EXPECT_EQ(resumed.counters(), planner.counters());
  // Ids continue: records of policies sent before the restart are not taken for new ones.
  const std::optional<motion::Policy> p = resumed.start();
  ASSERT_TRUE(p.has_value());
  EXPECT_GE(p->policy_id, planner.state().next_policy_id);
  EXPECT_EQ(p->update_count, planner.updates());
  // And it goes on learning from there.
  IntentData data2(config.intent);
  data2.restore(loaded->window);
  run(config, resumed, data2, 40);
  EXPECT_GT(resumed.updates(), planner.updates());
  std::remove(path.c_str());
}

TEST(LearnerCheckpoint, RefusesATruncatedOrAlteredFile) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  IntentData data(config.intent);
  run(config, planner, data, 30);
  const std::string text = serialize_learner_checkpoint(snapshot(config, planner, data));
  auto cut = parse_learner_checkpoint(text.substr(0, text.size() / 2), "cut");
  ASSERT_FALSE(cut.has_value());
  EXPECT_EQ(cut.error().kind, learning::CheckpointError::Kind::kChecksum);
  std::string altered = text;
  altered[altered.find("next_policy_id ") + 15] = '9';
  auto bad = parse_learner_checkpoint(altered, "altered");
  ASSERT_FALSE(bad.has_value());
  EXPECT_EQ(bad.error().kind, learning::CheckpointError::Kind::kChecksum);
  EXPECT_NE(bad.error().message.find("altered"), std::string::npos);
  auto other = parse_learner_checkpoint("hello\n", "other");
  ASSERT_FALSE(other.has_value());
  EXPECT_EQ(other.error().kind, learning::CheckpointError::Kind::kNotCheckpoint);
}

TEST(LearnerCheckpoint, SaveReplacesTheFileAtomically) {
  const LearnerServiceConfig config = make_config();
  RolloutPlanner planner(config);
  IntentData data(config.intent);
  const std::string path = temp_path("atomic");
  ASSERT_FALSE(save_learner_checkpoint(path, snapshot(config, planner, data)).has_value());
  run(config, planner, data, 20);
  ASSERT_FALSE(save_learner_checkpoint(path, snapshot(config, planner, data)).has_value());
  std::ifstream tmp(path + ".tmp");
  EXPECT_FALSE(tmp.good()) << "the temporary file is renamed, not left behind";
  auto loaded = load_learner_checkpoint(path);
  ASSERT_TRUE(loaded.has_value());
  EXPECT_EQ(loaded->planner.counters.records, 20u);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace exo::learner
