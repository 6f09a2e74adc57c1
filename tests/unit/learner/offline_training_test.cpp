// exo_learner --train-from: learning from a recording of a session (its Policy and CycleRecord
// samples, as exo_record writes them) into a checkpoint, without DDS. The session is the toy
// walker's (fake_trajectory.hpp) under a learner whose rollouts explore around its start.

#include "offline_training.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "cycle_sample.hpp"
#include "dds/qos.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "fake_trajectory.hpp"
#include "learner_checkpoint.hpp"
#include "payload.hpp"
#include "recording.hpp"
#include "samples.hpp"

namespace exo::learner {
namespace {

// The planner tests' set-up with the intent model on (small, so that it trains in a second)
// and updates rare enough that the recorded session explores around its start.
const std::string kYaml = std::string(testing::kToyMotionYaml) + R"(
learner:
  learning:
    seed: 7
    sigma: 1.0
    learn_goal: false
    exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 1000}
)" + std::string(testing::kToyCostYaml) +
                          R"(  intent:
    enabled: true
    min_points: 200
    window_points: 1500
    training: {num_inducing: 15, max_iterations: 60}
)";

LearnerServiceConfig make_config() { return testing::config_from_yaml(kYaml); }

template <typename PubSub>
record::Record to_record(std::uint32_t topic, typename PubSub::type sample) {
  PubSub type;
  record::Record r;
  r.topic = topic;
  EXPECT_TRUE(record::encode_payload(type, sample, r.payload));
  return r;
}

exo::CycleRecord to_sample(const RecordInput& in) {
  exo::CycleRecord s;
  s.policy_id(in.policy_id);
  s.rollout_id(in.rollout_id);
  s.leg(in.leg);
  testing::fill_points(in.cycle, s);
  return s;
}

// The cost of a planner's mean policy on the toy walker, per leg (what learning lowers).
double mean_cost(const RolloutPlanner& planner, std::size_t leg, const LearnerServiceConfig& c) {
  const learning::PolicyLearner* l = planner.leg_learner(leg);
  const motion::Policy mean = planner.mean_policy();
  const learning::GaitCycle cycle =
      testing::toy_cycle(c.motion, mean, static_cast<std::uint8_t>(leg));
  return l->cost().evaluate(cycle, l->shape_gain().distribution().mean).total_cost;
}

struct Session {
  std::string path;
  std::size_t cycles = 0;    ///< CycleRecords of the session
  std::size_t unsent = 0;    ///< of them, cycles of a policy the learner never sent (its
                             ///< built-in default before the first Policy arrived)
  std::size_t policies = 0;  ///< Policy samples
  std::uint32_t max_policy_id = 0;
};

// A session of `heel_strikes` leg cycles under a learner that explores (no update happens: the
// batch is larger), recorded as exo_record writes it, plus one record of a policy never sent
// and one with three points. With `cut`, the file ends in the middle of a record.
Session record_session(const LearnerServiceConfig& config, int heel_strikes, bool cut = false) {
  Session s;
  s.path = (std::filesystem::temp_directory_path() /
            ("exo_offline_" + std::to_string(::getpid()) + (cut ? "_cut" : "") + ".exorec"))
               .string();
  const std::vector<record::RecordedTopic> topics = {
      {dds::topics::kSensorFrame, "exo::SensorFrame"},
      {dds::topics::kCycleRecord, "exo::CycleRecord"},
      {dds::topics::kPolicy, "exo::Policy"}};
  record::RecordingWriter w = record::RecordingWriter::create(s.path, topics);
  RolloutPlanner online(config);
  testing::FakeTrajectory traj{config};
  auto publish = [&](const std::optional<motion::Policy>& p) {
    traj.offer(p);
    if (!p) return;
    exo::Policy sample;
    trajectory::to_policy_sample(*p, sample);
    EXPECT_TRUE(w.append(to_record<exo::PolicyPubSubType>(2, sample)));
    ++s.policies;
    s.max_policy_id = std::max(s.max_policy_id, p->policy_id);
  };
  publish(online.start());
  for (int i = 0; i < heel_strikes; ++i) {
    const RecordInput in = traj.heel_strike();
    EXPECT_TRUE(w.append(to_record<exo::CycleRecordPubSubType>(1, to_sample(in))));
    ++s.cycles;
    if (in.policy_id == 0) ++s.unsent;
    publish(online.on_record(in).policy);
  }
  RecordInput stranger = traj.heel_strike();
  stranger.policy_id = 999'999;
  EXPECT_TRUE(w.append(to_record<exo::CycleRecordPubSubType>(1, to_sample(stranger))));
  RecordInput short_cycle = traj.heel_strike();
  short_cycle.cycle.points.resize(3);
  EXPECT_TRUE(w.append(to_record<exo::CycleRecordPubSubType>(1, to_sample(short_cycle))));
  EXPECT_TRUE(w.append(record::Record{0, 0, 0, {1, 2, 3}}));  // another topic: ignored
  EXPECT_EQ(online.updates(), 0u) << "the recorded session should only explore";
  EXPECT_TRUE(w.flush());
  if (cut) {
    // A second recorder's last record, cut short (a recorder killed while writing).
    std::FILE* f = std::fopen(s.path.c_str(), "ab");
    const std::uint8_t partial[6] = {1, 0, 0, 0, 200, 0};
    std::fwrite(partial, 1, sizeof partial, f);
    std::fclose(f);
  }
  return s;
}

TEST(OfflineTraining, ARecordedSessionMovesEachLegsMeanToCheaperParametersAndFitsTheIntent) {
  const LearnerServiceConfig config = make_config();
  const Session session = record_session(config, 240);
  const OfflineResult r = train_from_recording(config, std::nullopt, session.path);
  const OfflineSummary& s = r.summary;
  std::printf("%s\n", summary_json(s).c_str());
  std::filesystem::remove(session.path);

  EXPECT_EQ(s.cycle_records, session.cycles + 2);
  EXPECT_EQ(s.policies, session.policies);
  EXPECT_EQ(s.other, 1u);
  EXPECT_EQ(s.undecodable, 0u);
  EXPECT_GT(session.unsent, 0u);
  EXPECT_EQ(s.unmatched, session.unsent + 1) << "the records of policies never sent";
  EXPECT_EQ(s.bad_cycles, 1u) << "the record with three points";
  EXPECT_EQ(s.legs[0].rollouts + s.legs[1].rollouts, session.cycles - session.unsent);
  EXPECT_TRUE(s.damaged.empty());

  const RolloutPlanner fresh(config);
  const RolloutPlanner trained(config, r.checkpoint.planner);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    ASSERT_TRUE(s.legs[leg].updated) << "leg " << leg;
    EXPECT_GT(s.legs[leg].mean_shift, 0.0);
    EXPECT_GT(s.legs[leg].effective_rollouts, 1.0);
    EXPECT_LT(s.legs[leg].best_cost, s.legs[leg].median_cost);
    const double before = mean_cost(fresh, leg, config);
    const double after = mean_cost(trained, leg, config);
    std::printf("leg %zu: mean policy cost %.4f before, %.4f after offline training\n", leg, before,
                after);
    EXPECT_LT(after, 0.9 * before) << "leg " << leg;
    // The exploration is not estimated from another learner's rollouts: it stays.
    EXPECT_DOUBLE_EQ(trained.leg_learner(leg)->shape_gain().distribution().sigma,
                     fresh.leg_learner(leg)->shape_gain().distribution().sigma);
  }
  EXPECT_TRUE(trained.validator().check(trained.mean_policy()).ok());
  EXPECT_GT(r.checkpoint.planner.next_policy_id, session.max_policy_id)
      << "a record of the recorded session could pass for this learner's";

  // The intent window holds the session's pairs; the fit is reported.
  ASSERT_TRUE(s.intent_trained) << s.intent_error;
  EXPECT_GE(s.intent_points, 200u);
  EXPECT_EQ(r.checkpoint.window[0].size(), s.intent_points);
  for (std::size_t j = 0; j < kJoints; ++j) {
    EXPECT_TRUE(std::isfinite(s.intent_rmse_rad[j]));
    EXPECT_LT(s.intent_rmse_rad[j], 0.1) << "joint " << j << " (the angle spans 0.5 rad)";
  }

  // What the online learner does with the checkpoint: it resumes, and trains the intent model
  // at once from the window.
  const std::string ckpt = session.path + ".ckpt";
  ASSERT_FALSE(save_learner_checkpoint(ckpt, r.checkpoint).has_value());
  auto loaded = load_learner_checkpoint(ckpt);
  std::filesystem::remove(ckpt);
  ASSERT_TRUE(loaded) << loaded.error().message;
  const RolloutPlanner resumed(config, loaded.value().planner);
  EXPECT_EQ(mean_cost(resumed, 0, config), mean_cost(trained, 0, config));
  IntentData data(config.intent);
  data.restore(loaded.value().window);
  EXPECT_TRUE(data.ready()) << "a restored window waits for more cycles before training";
}

TEST(OfflineTraining, ACheckpointIsTheStartAndACutRecordingKeepsWhatCameBeforeTheCut) {
  const LearnerServiceConfig config = make_config();
  const Session session = record_session(config, 30, /*cut=*/true);
  const OfflineResult first = train_from_recording(config, std::nullopt, session.path);
  EXPECT_FALSE(first.summary.damaged.empty()) << "the cut record is not reported";
  EXPECT_EQ(first.summary.cycle_records, session.cycles + 2);

  // Again from the first result: the window grows by the same pairs; the weighted average of
  // the same rollouts is the same mean (it does not compound).
  const OfflineResult second = train_from_recording(config, first.checkpoint, session.path);
  EXPECT_EQ(second.summary.intent_points,
            std::min<std::size_t>(2 * first.summary.intent_points, config.intent.window_points));
  EXPECT_LT(2 * first.summary.intent_points, config.intent.window_points);
  const RolloutPlanner a(config, first.checkpoint.planner);
  const RolloutPlanner b(config, second.checkpoint.planner);
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    EXPECT_TRUE(second.summary.legs[leg].updated);
    EXPECT_TRUE(a.leg_learner(leg)->shape_gain().distribution().mean.isApprox(
        b.leg_learner(leg)->shape_gain().distribution().mean));
  }

  // A checkpoint that has run a cheaper rollout than any recorded one keeps its mean: the
  // fresh state's mean here, with the right leg's best cost set below the recording's.
  PlannerState ahead = RolloutPlanner(config).state();
  ahead.legs[0]->shape_gain.best_cost = 0.5 * first.summary.legs[0].best_cost;
  LearnerCheckpoint start;
  start.planner = ahead;
  const OfflineResult third = train_from_recording(config, start, session.path);
  std::filesystem::remove(session.path);
  EXPECT_TRUE(third.summary.legs[0].kept_checkpoint_mean);
  EXPECT_FALSE(third.summary.legs[0].updated);
  EXPECT_FALSE(third.summary.legs[1].kept_checkpoint_mean);
  EXPECT_TRUE(third.summary.legs[1].updated);
  const RolloutPlanner fresh(config);
  const RolloutPlanner c(config, third.checkpoint.planner);
  EXPECT_EQ(c.leg_learner(0)->shape_gain().distribution().mean,
            fresh.leg_learner(0)->shape_gain().distribution().mean);
  EXPECT_NE(c.leg_learner(1)->shape_gain().distribution().mean,
            fresh.leg_learner(1)->shape_gain().distribution().mean);
}

TEST(OfflineTraining, AFileThatIsNoRecordingOrHasNoCycleRecordsIsRefusedNamingIt) {
  const LearnerServiceConfig config = make_config();
  const std::string dir = std::filesystem::temp_directory_path().string();
  const std::string missing = dir + "/exo_offline_missing.exorec";
  try {
    (void)train_from_recording(config, std::nullopt, missing);
    FAIL() << "a missing file was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(missing), std::string::npos) << e.what();
  }
  const std::string frames_only = dir + "/exo_offline_frames_" + std::to_string(::getpid());
  {
    record::RecordingWriter w = record::RecordingWriter::create(
        frames_only, {{dds::topics::kSensorFrame, "exo::SensorFrame"}});
    ASSERT_TRUE(w.append(record::Record{0, 0, 0, {1, 2, 3}}));
  }
  try {
    (void)train_from_recording(config, std::nullopt, frames_only);
    FAIL() << "a recording without CycleRecords was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no exo/CycleRecord"), std::string::npos) << e.what();
  }
  const std::string wrong_type = frames_only + "_type";
  {
    record::RecordingWriter w =
        record::RecordingWriter::create(wrong_type, {{dds::topics::kCycleRecord, "exo::Policy"}});
  }
  try {
    (void)train_from_recording(config, std::nullopt, wrong_type);
    FAIL() << "a CycleRecord topic of another type was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("recorded as type exo::Policy"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove(frames_only);
  std::filesystem::remove(wrong_type);
}

}  // namespace
}  // namespace exo::learner
