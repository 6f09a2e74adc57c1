#include "learning/checkpoint.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "policy_test_support.hpp"

namespace exo::learning {
namespace {

class CheckpointTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("exo_learning_checkpoint_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  std::filesystem::path dir_;
};

std::string read_all(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_all(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

// Runs a learner until `cycles` cycles are told, with reuse so every part of the state is
// populated (batch in progress, reused rollouts, goal learner).
PolicyLearner run(int cycles) {
  PolicyLearnerConfig c = testing::policy_config();
  c.shape_gain.options.reuse = 2;
  PolicyLearner learner(c, testing::policy_init(c.layout.n_basis),
                        testing::policy_activations(c.layout.n_basis));
  for (int i = 0; i < cycles; ++i) {
    const auto p = learner.propose();
    EXPECT_TRUE(p.has_value());
    (void)learner.tell(p->id, p->goal_id, testing::simulate(c.layout, *p));
  }
  return learner;
}

TEST_F(CheckpointTest, RoundTripsExactly) {
  const PolicyLearner learner = run(47);
  const LearningState s = learner.state();
  ASSERT_FALSE(s.shape_gain.fresh.empty());
  ASSERT_FALSE(s.shape_gain.reused.empty());
  ASSERT_TRUE(s.goal.has_value());
  ASSERT_FALSE(save_checkpoint(path("state.ckpt"), s).has_value());
  EXPECT_FALSE(std::filesystem::exists(path("state.ckpt.tmp")));
  const auto loaded = load_checkpoint(path("state.ckpt"));
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  // Bit-exact: the serialised forms are equal, and so are a few fields checked directly.
  EXPECT_EQ(serialize_checkpoint(loaded.value()), serialize_checkpoint(s));
  EXPECT_EQ(loaded->shape_gain.rng, s.shape_gain.rng);
  EXPECT_EQ(loaded->shape_gain.search.adaptation.updates, s.shape_gain.search.adaptation.updates);
  EXPECT_EQ(loaded->shape_gain.search.distribution.A, s.shape_gain.search.distribution.A);
  EXPECT_EQ(loaded->shape_gain.search.adaptation.p_c, s.shape_gain.search.adaptation.p_c);
  EXPECT_EQ(loaded->shape_gain.search.adaptation.p_succ, s.shape_gain.search.adaptation.p_succ);
  EXPECT_EQ(loaded->shape_gain.best_theta, s.shape_gain.best_theta);
  EXPECT_EQ(loaded->cycles, s.cycles);
}

// A learner restored from a checkpoint taken at a sequence boundary proposes exactly what the
// uninterrupted one proposes.
TEST_F(CheckpointTest, ResumedLearnerContinuesIdentically) {
  PolicyLearner original = run(46);  // 46 = 23 whole goal sequences of 2 cycles
  ASSERT_FALSE(save_checkpoint(path("state.ckpt"), original.state()).has_value());
  const auto loaded = load_checkpoint(path("state.ckpt"));
  ASSERT_TRUE(loaded.has_value()) << loaded.error().message;
  PolicyLearnerConfig c = testing::policy_config();
  c.shape_gain.options.reuse = 2;
  PolicyLearner resumed(c, testing::policy_init(c.layout.n_basis),
                        testing::policy_activations(c.layout.n_basis), loaded.value());
  for (int i = 0; i < 40; ++i) {
    const auto a = original.propose();
    const auto b = resumed.propose();
    ASSERT_TRUE(a.has_value() && b.has_value());
    ASSERT_EQ(a->id, b->id);
    ASSERT_EQ(a->theta, b->theta) << "cycle " << i;
    ASSERT_EQ(a->goal_rad, b->goal_rad);
    (void)original.tell(a->id, a->goal_id, testing::simulate(c.layout, *a));
    (void)resumed.tell(b->id, b->goal_id, testing::simulate(c.layout, *b));
  }
  EXPECT_EQ(original.shape_gain().updates(), resumed.shape_gain().updates());
}

TEST_F(CheckpointTest, RefusesACorruptFile) {
  ASSERT_FALSE(save_checkpoint(path("state.ckpt"), run(15).state()).has_value());
  std::string text = read_all(path("state.ckpt"));
  const std::size_t at = text.find("sigma ") + 8;
  text[at] = text[at] == '1' ? '2' : '1';
  write_all(path("state.ckpt"), text);
  const auto loaded = load_checkpoint(path("state.ckpt"));
  ASSERT_FALSE(loaded.has_value());
  EXPECT_EQ(loaded.error().kind, CheckpointError::Kind::kChecksum);
  EXPECT_NE(loaded.error().message.find("checksum mismatch"), std::string::npos);
  EXPECT_NE(loaded.error().message.find(path("state.ckpt")), std::string::npos);
}

TEST_F(CheckpointTest, RefusesATruncatedFile) {
  ASSERT_FALSE(save_checkpoint(path("state.ckpt"), run(15).state()).has_value());
  const std::string text = read_all(path("state.ckpt"));
  write_all(path("state.ckpt"), text.substr(0, text.size() / 2));
  const auto loaded = load_checkpoint(path("state.ckpt"));
  ASSERT_FALSE(loaded.has_value());
  EXPECT_EQ(loaded.error().kind, CheckpointError::Kind::kChecksum);
}

TEST_F(CheckpointTest, RefusesAnotherVersionAndForeignFiles) {
  std::string text = serialize_checkpoint(run(5).state());
  // Re-version and re-checksum, as a future build would write it.
  text = text.substr(0, text.rfind("checksum "));
  const std::string now = " " + std::to_string(kCheckpointVersion) + "\n";
  text.replace(text.find(now), now.size(), " " + std::to_string(kCheckpointVersion + 1) + "\n");
  char sum[32];
  std::snprintf(sum, sizeof sum, "%016llx", static_cast<unsigned long long>(fnv1a64(text)));
  text += std::string("checksum ") + sum + "\n";
  auto v = parse_checkpoint(text, "future.ckpt");
  ASSERT_FALSE(v.has_value());
  EXPECT_EQ(v.error().kind, CheckpointError::Kind::kVersion);

  auto foreign = parse_checkpoint("hello: world\n", "foreign.yaml");
  ASSERT_FALSE(foreign.has_value());
  EXPECT_EQ(foreign.error().kind, CheckpointError::Kind::kNotCheckpoint);

  const auto missing = load_checkpoint(path("does_not_exist"));
  ASSERT_FALSE(missing.has_value());
  EXPECT_EQ(missing.error().kind, CheckpointError::Kind::kIo);
}

TEST_F(CheckpointTest, RestoreRefusesAStateOfAnotherShape) {
  const LearningState s = run(12).state();
  PolicyLearnerConfig c =
      testing::policy_config(std::string(testing::kPolicyYaml) + "joints: [right_hip]\n");
  EXPECT_THROW(PolicyLearner(c, testing::policy_init(c.layout.n_basis), std::nullopt, s),
               std::invalid_argument);
  PolicyLearnerConfig other = testing::policy_config();
  other.shape_gain.algorithm = Algorithm::kCmaes;
  EXPECT_THROW(PolicyLearner(other, testing::policy_init(other.layout.n_basis), std::nullopt, s),
               std::invalid_argument);
}

}  // namespace
}  // namespace exo::learning
