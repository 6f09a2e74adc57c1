// exo_learner's configuration: sizes and bounds come from the trajectory service's motion
// section, and keys that would contradict it are refused.

#include "learner_config.hpp"

#include <unistd.h>

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace exo::learner {
namespace {

LearnerServiceConfig parse(const std::string& yaml, const std::string& name = "test.yaml") {
  const config::Document doc = config::Document::from_string(yaml, name);
  LearnerServiceConfig c = LearnerServiceConfig::from_config(doc.root());
  doc.finish();
  return c;
}

std::string error_of(const std::string& yaml) {
  try {
    (void)parse(yaml);
  } catch (const config::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(LearnerConfig, TakesSizesAndBoundsFromTheMotionSection) {
  const LearnerServiceConfig c = parse(R"(
motion:
  shape_basis: {count: 12}
  gain_basis: {count: 5}
  gains: {kp_min_nm_per_rad: 15, kp_max_nm_per_rad: 200, kp_initial_nm_per_rad: 40}
  bounds: {shape_weight_max_abs: 3.0, goal_min_rad: [-1, -1, -1, -1], goal_max_rad: [1, 1, 1, 1]}
)");
  EXPECT_EQ(c.learning.layout.n_shape(), 12u);
  EXPECT_EQ(c.learning.layout.n_gain(), 5u);
  EXPECT_EQ(c.learning.layout.dim(), 4 * 17);
  EXPECT_DOUBLE_EQ(c.learning.gain_min_nm_per_rad, 15.0);
  EXPECT_DOUBLE_EQ(c.learning.gain_max_nm_per_rad, 200.0);
  EXPECT_DOUBLE_EQ(c.learning.initial_gain_nm_per_rad, 40.0);
  EXPECT_DOUBLE_EQ(c.learning.shape_max_rad, 3.0);
  EXPECT_DOUBLE_EQ(c.learning.shape_min_rad, -3.0);
  EXPECT_EQ(c.intent.features.size, 2u);
}

TEST(LearnerConfig, RefusesBoundsThatBelongToTheMotionSection) {
  EXPECT_NE(error_of("learner: {learning: {bounds: {gain_nm_per_rad: [10, 90]}}}\n")
                .find("learner.learning.bounds.gain_nm_per_rad"),
            std::string::npos);
  EXPECT_NE(error_of("learner: {learning: {n_basis: 4}}\n").find("learner.learning.n_basis"),
            std::string::npos);
  EXPECT_NE(
      error_of("learner: {intent: {features: [prev_velocity]}}\n").find("learner.intent.features"),
      std::string::npos);
  EXPECT_NE(
      error_of("learner: {initial_goal_rad: [0, 5, 0, 0]}\n").find("learner.initial_goal_rad"),
      std::string::npos);
}

TEST(LearnerConfig, ReadsTheMotionSectionOfAnotherFile) {
  const std::string dir = "/tmp/exo_learner_cfg_" + std::to_string(getpid());
  ASSERT_EQ(std::system(("mkdir -p " + dir).c_str()), 0);
  std::ofstream(dir + "/trajectory.yaml") << "trajectory: {whatever: 1}\nmotion:\n  shape_basis: "
                                             "{count: 7}\n  gain_basis: {count: 7}\n";
  const std::string yaml = "learner: {motion_file: trajectory.yaml}\n";
  const config::Document doc = config::Document::from_string(yaml, dir + "/learner.yaml");
  const LearnerServiceConfig c = LearnerServiceConfig::from_config(doc.root());
  doc.finish();
  EXPECT_EQ(c.learning.layout.n_shape(), 7u);
  EXPECT_EQ(c.learning.layout.n_gain(), 7u);
  EXPECT_EQ(c.motion_source, dir + "/trajectory.yaml:motion");
  EXPECT_NE(error_of("motion: {}\nlearner: {motion_file: x.yaml}\n").find("learner.motion_file"),
            std::string::npos);
  EXPECT_NE(error_of("learner: {motion_file: /nonexistent/t.yaml}\n").find("learner.motion_file"),
            std::string::npos);
  ASSERT_EQ(std::system(("rm -rf " + dir).c_str()), 0);
}

}  // namespace
}  // namespace exo::learner
