// The SPGP data window from CycleRecords and its training into models of the form
// exo_gait_phase accepts.

#include "intent_data.hpp"

#include <gtest/gtest.h>

#include "motion/policy.hpp"
#include "toy_walker.hpp"

namespace exo::learner {
namespace {

TEST(IntentData, TakesPairsOfConsecutivePointsOfTheRecordsOwnLeg) {
  IntentConfig c;
  c.window_points = 100;
  c.min_points = 20;
  c.train_every_cycles = 2;
  IntentData data(c);
  motion::MotionConfig m;
  m.recorder.points = 30;
  const motion::Policy p = motion::flat_policy(m, JointVector::Zero());
  const learning::GaitCycle right = testing::toy_cycle(m, p, 0);
  data.add_cycle(right);
  EXPECT_EQ(data.window()[0].size(), 29u);
  EXPECT_EQ(data.window()[1].size(), 29u);
  EXPECT_EQ(data.window()[2].size(), 0u);
  // x = (q_{k-1}, F_{k-1}), y = q_k.
  const IntentPair& first = data.window()[1].front();
  EXPECT_DOUBLE_EQ(first.x[0], right.points[0].q_rad[1]);
  EXPECT_DOUBLE_EQ(first.x[1], right.points[0].force_n[1]);
  EXPECT_DOUBLE_EQ(first.y, right.points[1].q_rad[1]);
  EXPECT_FALSE(data.ready());  // the left joints have no data yet
  for (int i = 0; i < 5; ++i) {
    data.add_cycle(testing::toy_cycle(m, p, 0));
    data.add_cycle(testing::toy_cycle(m, p, 1));
  }
  EXPECT_EQ(data.window()[0].size(), 100u);  // the newest window_points are kept
  EXPECT_TRUE(data.ready());
  (void)data.snapshot();
  EXPECT_FALSE(data.ready());  // until train_every_cycles new cycles arrive
}

TEST(IntentData, TrainsFourValidModelsWithTheConfiguredInputDimension) {
  IntentConfig c;
  c.min_points = 50;
  c.train_every_cycles = 1;
  c.training.num_inducing = 10;
  c.training.optimiser.max_iterations = 30;
  IntentData data(c);
  motion::MotionConfig m;
  m.recorder.points = 40;
  motion::Policy p = motion::flat_policy(m, JointVector::Zero());
  for (int i = 0; i < 4; ++i) {
    for (auto& jp : p.joints) jp.goal_rad = 0.05 * i;  // some spread in the force
    data.add_cycle(testing::toy_cycle(m, p, 0));
    data.add_cycle(testing::toy_cycle(m, p, 1));
  }
  ASSERT_TRUE(data.ready());
  IntentTrainer trainer(c.training);
  ASSERT_TRUE(trainer.submit(data.snapshot()));
  EXPECT_FALSE(trainer.submit(TrainingSet{}));  // one job at a time
  std::optional<TrainedIntent> r;
  for (int i = 0; i < 600 && !r; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    r = trainer.poll();
  }
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->error.empty()) << r->error;
  for (const spgp::Model& model : r->models) {
    EXPECT_TRUE(model.validate().ok()) << model.validate().reason;
    EXPECT_EQ(model.input_dim, 2u);
    EXPECT_EQ(model.num_inducing, 10u);
  }
  for (double e : r->rmse_rad) EXPECT_LT(e, 0.05);
}

}  // namespace
}  // namespace exo::learner
