// exo_trajectory's start-up policy (persisted file, default file, imitation, flat) and its
// policy inbox (validation on the listener thread, hand-over, the mean to persist).

#include <unistd.h>

#include <gtest/gtest.h>
#include <spdlog/sinks/ostream_sink.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "motion/policy_file.hpp"
#include "samples.hpp"
#include "trajectory_service.hpp"

namespace exo::trajectory {
namespace {

struct TempDir {
  std::string path = "/tmp/exo_traj_unit_" + std::to_string(getpid()) + "_" +
                     ::testing::UnitTest::GetInstance()->current_test_info()->name();
  TempDir() { std::system(("mkdir -p " + path).c_str()); }
  ~TempDir() { std::system(("rm -rf " + path).c_str()); }
};

TrajectoryConfig config_in(const TempDir& dir) {
  TrajectoryConfig c;
  c.pilot = "anna";
  c.policy_dir = dir.path;
  c.default_profile = std::string(EXO_SOURCE_DIR) + "/deploy/profiles/flat_walking.yaml";
  return c;
}

motion::Policy valid_policy(const motion::MotionConfig& config, std::uint32_t id) {
  JointVector goals;
  goals << 0.1, 0.3, 0.1, 0.3;
  motion::Policy p = motion::flat_policy(config, goals);
  p.policy_id = id;
  return p;
}

TEST(StartPolicy, WithoutAFileThePilotsGaitIsImitated) {
  TempDir dir;
  const StartPolicy s = choose_start_policy(config_in(dir), "");
  EXPECT_TRUE(s.refused.empty());
  EXPECT_NE(s.source.find("imitation of"), std::string::npos) << s.source;
  // The knee swings in flat walking: the imitated shape is not flat.
  EXPECT_GT(s.policy.joints[1].shape_weights.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_GT(s.policy.joints[1].goal_rad, 0.1);  // mean knee flexion
}

TEST(StartPolicy, APersistedPolicyIsLoaded) {
  TempDir dir;
  const TrajectoryConfig c = config_in(dir);
  ASSERT_TRUE(motion::save_policy_file(policy_path(c), valid_policy(c.motion, 31), "anna").ok());
  const StartPolicy s = choose_start_policy(c, "");
  EXPECT_TRUE(s.refused.empty()) << s.refused;
  EXPECT_EQ(s.policy.policy_id, 31u);
  EXPECT_EQ(s.source, "file " + policy_path(c));
}

TEST(StartPolicy, ADamagedFileIsRefusedAndTheDefaultUsed) {
  TempDir dir;
  const TrajectoryConfig c = config_in(dir);
  ASSERT_TRUE(motion::save_policy_file(policy_path(c), valid_policy(c.motion, 31), "anna").ok());
  // Flip one digit of a weight: the checksum no longer matches.
  std::ifstream in(policy_path(c));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("gain_weights 10 50");
  ASSERT_NE(at, std::string::npos);
  text[at + 17] = '6';
  std::ofstream(policy_path(c)) << text;
  const StartPolicy s = choose_start_policy(c, "");
  EXPECT_NE(s.refused.find("checksum"), std::string::npos) << s.refused;
  EXPECT_NE(s.source.find("imitation of"), std::string::npos);
  EXPECT_EQ(s.policy.policy_id, 0u);
}

TEST(StartPolicy, AnotherPilotsOrAnUnfittingFileIsRefused) {
  TempDir dir;
  TrajectoryConfig c = config_in(dir);
  ASSERT_TRUE(motion::save_policy_file(policy_path(c), valid_policy(c.motion, 5), "bert").ok());
  StartPolicy s = choose_start_policy(c, "");
  EXPECT_NE(s.refused.find("pilot 'bert'"), std::string::npos) << s.refused;

  // Saved with 25 shape weights; the configuration now has 20.
  ASSERT_TRUE(motion::save_policy_file(policy_path(c), valid_policy(c.motion, 5), "anna").ok());
  c.motion.shape_basis.count = 20;
  s = choose_start_policy(c, "");
  EXPECT_NE(s.refused.find("does not fit"), std::string::npos) << s.refused;
  EXPECT_EQ(s.policy.joints[0].shape_weights.size(), 20);
}

TEST(StartPolicy, ABrokenDefaultIsAConfigurationError) {
  TempDir dir;
  TrajectoryConfig c = config_in(dir);
  c.default_policy_file = dir.path + "/missing.policy";
  EXPECT_THROW((void)choose_start_policy(c, "t.yaml"), config::ConfigError);
  c.default_policy_file.clear();
  c.default_profile = dir.path + "/missing.yaml";
  try {
    (void)choose_start_policy(c, "t.yaml");
    FAIL() << "no error";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("trajectory.default_policy.profile"), std::string::npos)
        << e.what();
  }
  c.default_profile.clear();
  const StartPolicy flat = choose_start_policy(c, "");
  EXPECT_NE(flat.source.find("flat"), std::string::npos);
}

TEST(TrajectoryConfigTest, PilotNameIsCheckedAndTheCommandLineWins) {
  config::Document bad = config::Document::from_string("trajectory: {pilot: 'a/b'}\n", "t.yaml");
  EXPECT_THROW((void)TrajectoryConfig::from_config(bad.root(), {}), config::ConfigError);
  config::Document good =
      config::Document::from_string("trajectory: {pilot: anna, policy_dir: /x}\n", "t.yaml");
  const TrajectoryConfig c = TrajectoryConfig::from_config(good.root(), {{"pilot", "bert"}});
  EXPECT_EQ(c.pilot, "bert");
  EXPECT_EQ(policy_path(c), "/x/bert.policy");
  EXPECT_THROW((void)TrajectoryConfig::from_config(good.root(), {{"pilot", ".."}}),
               config::ConfigError);
}

class PolicyInboxTest : public ::testing::Test {
 protected:
  std::ostringstream log_text;
  std::shared_ptr<spdlog::logger> logger = std::make_shared<spdlog::logger>(
      "inbox", std::make_shared<spdlog::sinks::ostream_sink_st>(log_text));
  motion::MotionConfig config;
  PolicyInbox inbox{config, logger};

  void offer(const motion::Policy& p) {
    exo::Policy s;
    to_policy_sample(p, s);
    inbox.on_sample(s, dds::TakeInfo{});
  }
};

TEST_F(PolicyInboxTest, InvalidPoliciesAreRejectedWithTheReasonAndNotHandedOver) {
  motion::Policy nan = valid_policy(config, 2);
  nan.joints[1].shape_weights[3] = std::nan("");
  offer(nan);
  motion::Policy stiff = valid_policy(config, 3);
  stiff.joints[0].gain_weights[2] = config.gains.kp_max_nm_per_rad + 1.0;
  offer(stiff);
  motion::Policy soft = valid_policy(config, 4);
  soft.joints[3].gain_weights[0] = config.gains.kp_min_nm_per_rad - 0.5;
  offer(soft);
  EXPECT_EQ(inbox.received(), 3u);
  EXPECT_EQ(inbox.rejected(), 3u);
  motion::Policy out;
  EXPECT_FALSE(inbox.pop_into(out));
  EXPECT_FALSE(inbox.take_mean().has_value());
  const std::string text = log_text.str();
  EXPECT_NE(text.find("event=policy_rejected policy_id=2"), std::string::npos) << text;
  EXPECT_NE(text.find("policy_id=3"), std::string::npos);
  EXPECT_NE(text.find("policy_id=4"), std::string::npos);
}

TEST_F(PolicyInboxTest, AValidExploringPolicyIsHandedOverAndItsMeanKeptForSaving) {
  motion::Policy p = valid_policy(config, 9);
  p.exploring = true;
  p.rollout_id = 3;
  for (motion::JointPolicy& j : p.joints) {
    j.shape_noise = motion::BasisVector::Constant(j.shape_weights.size(), 0.5);
    j.gain_noise = motion::BasisVector::Constant(j.gain_weights.size(), 4.0);
  }
  offer(p);
  EXPECT_EQ(inbox.rejected(), 0u);
  motion::Policy out;
  ASSERT_TRUE(inbox.pop_into(out));
  EXPECT_EQ(out.policy_id, 9u);
  EXPECT_EQ(out.rollout_id, 3u);
  EXPECT_TRUE(out.exploring);
  std::optional<motion::Policy> mean = inbox.take_mean();
  ASSERT_TRUE(mean.has_value());
  EXPECT_FALSE(mean->exploring);
  EXPECT_EQ(mean->rollout_id, 0u);
  EXPECT_DOUBLE_EQ(mean->joints[0].gain_weights[0], config.gains.kp_initial_nm_per_rad - 4.0);
  EXPECT_FALSE(inbox.take_mean().has_value()) << "the mean is handed out once";
}

TEST_F(PolicyInboxTest, AFullQueueDropsAndCounts) {
  for (std::uint32_t i = 1; i <= PolicyInbox::kDepth + 2; ++i) offer(valid_policy(config, i));
  EXPECT_EQ(inbox.queue_drops(), 2u);
  motion::Policy out;
  for (std::uint32_t i = 1; i <= PolicyInbox::kDepth; ++i) {
    ASSERT_TRUE(inbox.pop_into(out));
    EXPECT_EQ(out.policy_id, i);
  }
  EXPECT_FALSE(inbox.pop_into(out));
}

}  // namespace
}  // namespace exo::trajectory
