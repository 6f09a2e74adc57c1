// TrajectoryService::update(), the real-time path of exo_trajectory, allocates nothing: the
// service runs in-process on a real DDS participant, the test feeds it SensorFrame,
// IntentEstimate, GaitPhase and Policy samples through DDS and calls update() on its own thread
// under the allocation counter, over several gait cycles with heel strikes, completed cycle
// records, a policy switch per leg and an invalid policy.

#include <gtest/gtest.h>
#include <spdlog/sinks/null_sink.h>

#include <cmath>

#include "alloc_counter.hpp"
#include "dds/endpoints.hpp"
#include "dds/participant.hpp"
#include "dds/rt_endpoints.hpp"
#include "dds/wakeup.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/intent_estimatePubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "logging/rt_log.hpp"
#include "process.hpp"
#include "rt/clock.hpp"
#include "samples.hpp"
#include "service/status_board.hpp"
#include "trajectory_service.hpp"

namespace exo::trajectory {
namespace {

constexpr int kCycleSamples = 400;  // a 0.4 s gait cycle at 1 kHz
constexpr double kTwoPi = 2.0 * M_PI;

TEST(TrajectoryServiceUpdate, AllocatesNothingOverGaitCyclesPolicySwitchesAndRecords) {
  {  // The counter counts: otherwise this test could not fail.
    test::AllocScope scope;
    std::string text(static_cast<std::size_t>(100 + rt::now_ns() % 7), 'x');  // heap
    volatile char sink = text[50];
    (void)sink;
    ASSERT_GE(scope.stop(), 1u);
  }
  const int domain = test::unique_domain_id();
  const config::Document doc = config::Document::from_string(
      "trajectory:\n  pilot: alloc\n  default_policy: {profile: " + std::string(EXO_SOURCE_DIR) +
          "/deploy/profiles/flat_walking.yaml}\n"
          "motion: {recorder: {min_cycle_s: 0.2}}\n",
      "<test>");
  TrajectoryService service;
  service.load_config(doc.root(), {});

  dds::DdsConfig dc;
  dc.domain_id = domain;
  dc.participant_name = "trajectory_under_test";
  dds::Participant participant(dc);
  service::StatusBoard board;
  logging::RtLog rt_log;
  dds::Wakeup wakeup;
  dds::PublisherThread publisher;
  service::Context ctx;
  ctx.logger =
      std::make_shared<spdlog::logger>("t", std::make_shared<spdlog::sinks::null_sink_mt>());
  ctx.participant = &participant;
  ctx.status = &board;
  ctx.rt_log = &rt_log;
  ctx.wakeup = &wakeup;
  ctx.publisher = &publisher;
  service.configure(ctx);
  publisher.start();
  service.activate();  // the CycleRecord writer thread

  dds::DdsConfig tc = dc;
  tc.participant_name = "tester";
  dds::Participant tester(tc);
  dds::Writer<exo::SensorFramePubSubType> frames(tester, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime);
  dds::Writer<exo::IntentEstimatePubSubType> intents(tester, dds::topics::kIntentEstimate,
                                                     dds::TopicClass::kRealTime);
  dds::Writer<exo::GaitPhasePubSubType> phases(tester, dds::topics::kGaitPhase,
                                               dds::TopicClass::kRealTime);
  dds::Writer<exo::PolicyPubSubType> policies(tester, dds::topics::kPolicy,
                                              dds::TopicClass::kState);
  dds::Wakeup seen;
  dds::RtReader<exo::DesiredTrajectoryPubSubType> desired(tester, dds::topics::kDesiredTrajectory,
                                                          dds::TopicClass::kRealTime, &seen);
  dds::Reader<exo::CycleRecordPubSubType> records(tester, dds::topics::kCycleRecord,
                                                  dds::TopicClass::kRecord);
  const std::int64_t match_until = rt::now_ns() + 5'000'000'000;
  while (phases.counters().readers_matched.load() == 0 && rt::now_ns() < match_until) {
    usleep(10'000);
  }
  ASSERT_GT(phases.counters().readers_matched.load(), 0) << "service's reader never matched";

  motion::MotionConfig motion_config =
      motion::MotionConfig::from_config(doc.root().child("motion"));
  JointVector goals;
  goals << 0.1, 0.3, 0.1, 0.3;
  motion::Policy rollout = motion::flat_policy(motion_config, goals);
  rollout.policy_id = 5;
  rollout.rollout_id = 1;
  rollout.exploring = true;
  for (motion::JointPolicy& j : rollout.joints) {
    j.shape_noise = motion::BasisVector::Zero(j.shape_weights.size());
    j.gain_noise = motion::BasisVector::Constant(j.gain_weights.size(), 2.0);
  }
  exo::Policy valid, invalid;
  to_policy_sample(rollout, valid);
  invalid = valid;
  invalid.policy_id(6);
  invalid.joints()[0].gain_weights()[0] = 1e6;

  exo::SensorFrame f;
  exo::IntentEstimate e;
  exo::GaitPhase g;
  exo::DesiredTrajectory d;
  std::size_t allocations = 0;
  std::uint64_t updates = 0, desired_seen = 0;
  const std::int64_t t0 = rt::now_ns();
  constexpr int kSamples = 4 * kCycleSamples + 50;
  for (int k = 1; k <= kSamples; ++k) {
    const auto seq = static_cast<std::uint64_t>(k);
    const std::int64_t stamp = t0 + static_cast<std::int64_t>(k) * 1'000'000;
    const double right = kTwoPi * static_cast<double>(k % kCycleSamples) / kCycleSamples;
    const double left = std::fmod(right + M_PI, kTwoPi);
    f.seq(seq);
    f.source_stamp_ns(stamp);
    f.q_rad({0.1 * std::sin(right), 0.3, 0.1 * std::sin(left), 0.3});
    e.seq(seq);
    e.source_stamp_ns(stamp);
    e.q_intent_rad(f.q_rad());
    g.seq(seq);
    g.source_stamp_ns(stamp);
    g.phase_rad({right, right, left, left});
    g.amplitude({1.0, 1.0, 1.0, 1.0});
    g.omega_rad_s(kTwoPi / 0.4);
    g.state(exo::GAIT_WALKING);
    std::uint8_t mask = 0;
    if (k % kCycleSamples == 0) mask |= 1;
    if ((k + kCycleSamples / 2) % kCycleSamples == 0) mask |= 2;
    g.heel_strike_mask(mask);
    ASSERT_TRUE(frames.write(f));
    ASSERT_TRUE(intents.write(e));
    ASSERT_TRUE(phases.write(g));
    if (k == 2 * kCycleSamples + 100) {
      ASSERT_TRUE(policies.write(valid));
    }
    if (k == 2 * kCycleSamples + 150) {
      ASSERT_TRUE(policies.write(invalid));
    }

    (void)dds::Wakeup::wait_any({wakeup.fd()}, 100'000'000);
    wakeup.drain();
    {
      test::AllocScope scope;
      (void)service.update(rt::now_ns());
      allocations += scope.stop();
    }
    ++updates;
    while (desired.take(d)) ++desired_seen;
  }
  usleep(200'000);
  (void)service.update(rt::now_ns());  // whatever arrived last
  while (desired.take(d)) ++desired_seen;
  service.report();

  EXPECT_EQ(allocations, 0u) << "update() allocated on the real-time thread";
  // The run did what the real-time path has to do.
  EXPECT_GT(board.counter("gait_samples").load(), static_cast<std::uint64_t>(kSamples * 9 / 10));
  EXPECT_GT(desired_seen, static_cast<std::uint64_t>(kSamples * 9 / 10));
  EXPECT_GE(board.counter("policies_applied").load(), 2u) << "the rollout ran on both legs";
  EXPECT_GE(board.counter("cycles_completed").load(), 4u);
  EXPECT_EQ(board.counter("policies_rejected").load(), 1u);
  exo::CycleRecord r;
  int records_seen = 0;
  while (records.take(r)) ++records_seen;
  EXPECT_GE(records_seen, 4);
  publisher.stop();
  service.shutdown();
}

}  // namespace
}  // namespace exo::trajectory
