// The real-time path of exo_gait_phase allocates nothing: GaitPhaseService::update() built
// in-process with a real DDS participant (shared memory), fed SensorFrames through a DDS writer,
// with the allocation counter armed around every update() call on the calling (real-time)
// thread. Both intent paths are covered: the fallback, and an accepted IntentModel (SPGP
// prediction); the frames carry a walking foot-switch pattern, so heel strikes, resets and
// state changes happen inside the counted cycles.

#include <gtest/gtest.h>

#include <spdlog/spdlog.h>

#include <cmath>
#include <thread>

#include "alloc_counter.hpp"
#include "gait_phase_service.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using namespace std::chrono_literals;

// A hand-made valid model, M = 3 pseudo-inputs for D = 2 inputs (prev_angle, cuff_force).
exo::IntentModel valid_model(std::uint32_t id) {
  exo::IntentModel m;
  m.model_id(id);
  m.input_dim(2);
  m.num_inducing(3);
  for (std::size_t j = 0; j < 4; ++j) {
    exo::JointIntentModel& jm = m.joints()[j];
    jm.input_mean({0.1, 2.0});
    jm.input_scale({0.5, 10.0});
    jm.output_mean_rad(0.05 * static_cast<double>(j + 1));
    jm.length_scales({1.0, 2.0});
    jm.signal_variance(0.04);
    jm.noise_variance(1e-4);
    jm.inducing_inputs({-1.0, 0.0, 0.0, 0.5, 1.0, -0.5});
    jm.alpha({0.3, -0.2, 0.1 * static_cast<double>(j)});
    jm.l_m({0.2, 0.0, 0.0, 0.1, 0.18, 0.0, 0.05, 0.02, 0.19});
    jm.l_q({0.3, 0.0, 0.0, 0.1, 0.25, 0.0, 0.04, 0.03, 0.22});
  }
  return m;
}

class GaitPhaseServiceAlloc : public ::testing::Test {
 protected:
  void SetUp() override {
    dds::DdsConfig c;
    c.domain_id = test::unique_domain_id();
    c.participant_name = "gait_phase_alloc_test";
    c.transport = dds::Transport::kSharedMemory;
    participant_ = std::make_unique<dds::Participant>(c);
    ctx_.logger = spdlog::default_logger();
    ctx_.participant = participant_.get();
    ctx_.status = &board_;
    ctx_.rt_log = &rt_log_;
    ctx_.wakeup = &wakeup_;
    ctx_.publisher = &publisher_;
    const config::Document doc = config::Document::from_string(
        "gait_phase: {features: [prev_angle, cuff_force]}\n", "gait_phase.yaml");
    service_.load_config(doc.root(), {});
    doc.finish();
    service_.configure(ctx_);
    publisher_.start();
    feeder_ = std::make_unique<dds::Writer<exo::SensorFramePubSubType>>(
        *participant_, dds::topics::kSensorFrame, dds::TopicClass::kRealTime);
    phases_ = std::make_unique<dds::Reader<exo::GaitPhasePubSubType>>(
        *participant_, dds::topics::kGaitPhase, dds::TopicClass::kRealTime);
    intents_ = std::make_unique<dds::Reader<exo::IntentEstimatePubSubType>>(
        *participant_, dds::topics::kIntentEstimate, dds::TopicClass::kRealTime);
    models_ = std::make_unique<dds::Writer<exo::IntentModelPubSubType>>(
        *participant_, dds::topics::kIntentModel, dds::TopicClass::kState);
    for (int i = 0; i < 1000 && (feeder_->counters().readers_matched.load() == 0 ||
                                 phases_->counters().writers_matched.load() == 0 ||
                                 intents_->counters().writers_matched.load() == 0 ||
                                 models_->counters().readers_matched.load() == 0);
         ++i) {
      std::this_thread::sleep_for(2ms);
    }
    stamp0_ = rt::now_ns();
  }
  void TearDown() override {
    models_.reset();
    intents_.reset();
    phases_.reset();
    feeder_.reset();
    publisher_.stop();
    service_.shutdown();
  }

  // One SensorFrame in, update() until it has been processed; returns the allocations made
  // inside update(). Stamps advance 1 ms per frame and the switches follow a 1.1 s stride
  // (heel down for 40 %, toe from 8 % to 62 %, left half a stride behind), so the estimator
  // walks. Delivery is asynchronous, so each call waits for its input (generous time-out).
  std::size_t cycle(std::uint64_t seq, bool count) {
    const std::int64_t stamp = stamp0_ + static_cast<std::int64_t>(seq) * 1'000'000;
    frame_.seq(seq);
    frame_.source_stamp_ns(stamp);
    for (std::size_t l = 0; l < kLegs; ++l) {
      const double u =
          std::fmod(static_cast<double>(seq) * 0.001 / 1.1 + 0.5 * static_cast<double>(l), 1.0);
      frame_.heel_contact()[l] = u < 0.40;
      frame_.toe_contact()[l] = u >= 0.08 && u < 0.62;
    }
    for (std::size_t j = 0; j < kJoints; ++j) {
      frame_.q_rad()[j] =
          0.3 * std::sin(static_cast<double>(seq) * 0.0057 + static_cast<double>(j));
      frame_.cuff_force_n()[j] = 5.0 * std::cos(static_cast<double>(seq) * 0.0057);
    }
    EXPECT_TRUE(feeder_->write(frame_));
    std::size_t allocations = 0;
    const std::int64_t give_up = rt::now_ns() + 2'000'000'000;
    bool processed = false;
    while (!processed && rt::now_ns() < give_up) {
      (void)dds::Wakeup::wait_any({wakeup_.fd()}, 10'000'000);
      wakeup_.drain();
      std::int64_t got = -1;
      if (count) {
        test::AllocScope scope;
        got = service_.update(rt::now_ns());
        allocations += scope.stop();
      } else {
        got = service_.update(rt::now_ns());
      }
      processed = got == stamp;
    }
    EXPECT_TRUE(processed) << "frame " << seq << " never reached the service";
    return allocations;
  }

  std::uint64_t counter(const std::string& name) const {
    for (std::size_t i = 0; i < board_.counter_count(); ++i) {
      if (board_.counter_name(i) == name) return board_.counter_value(i);
    }
    return 0;
  }

  // Takes what the service published; returns the newest GaitPhase seq and intent model_id.
  void drain_outputs() {
    exo::GaitPhase p;
    while (phases_->take(p)) {
      last_phase_seq_ = p.seq();
      if (p.state() == exo::GAIT_WALKING) walking_ = true;
    }
    exo::IntentEstimate e;
    while (intents_->take(e)) last_model_id_ = e.model_id();
  }
  // Drains until the phase of frame `seq` is in, or 5 s: the publisher thread and the delivery
  // are late by hundreds of ms on a loaded machine (a CI run saw 119 of 4700 missing at 100 ms).
  void drain_until(std::uint64_t seq) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    do {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      drain_outputs();
    } while (last_phase_seq_ < seq && std::chrono::steady_clock::now() < until);
  }

  std::unique_ptr<dds::Participant> participant_;
  service::StatusBoard board_;
  logging::RtLog rt_log_;
  dds::Wakeup wakeup_;
  dds::PublisherThread publisher_;
  service::Context ctx_;
  gait_phase::GaitPhaseService service_;
  std::unique_ptr<dds::Writer<exo::SensorFramePubSubType>> feeder_;
  std::unique_ptr<dds::Reader<exo::GaitPhasePubSubType>> phases_;
  std::unique_ptr<dds::Reader<exo::IntentEstimatePubSubType>> intents_;
  std::unique_ptr<dds::Writer<exo::IntentModelPubSubType>> models_;
  exo::SensorFrame frame_;
  std::int64_t stamp0_ = 0;
  std::uint64_t last_phase_seq_ = 0;
  bool walking_ = false;
  std::uint32_t last_model_id_ = 0xFFFFFFFF;
};

TEST_F(GaitPhaseServiceAlloc, UpdateAllocatesNothingWithTheFallbackOrAModel) {
  // Warm-up: the first frames may take one-time paths (DDS reader/writer caches).
  std::uint64_t seq = 0;
  while (seq < 300) (void)cycle(++seq, false);

  std::size_t fallback_allocs = 0;
  while (seq < 2500) fallback_allocs += cycle(++seq, true);
  drain_until(seq);
  EXPECT_EQ(fallback_allocs, 0u) << "update() allocated on the real-time path (fallback intent)";
  EXPECT_EQ(last_model_id_, 0u);

  // A model arrives; report() (status thread, allowed to allocate) validates and loads it; the
  // next update() switches banks.
  ASSERT_TRUE(models_->write(valid_model(7)));
  const auto until = std::chrono::steady_clock::now() + 5s;
  const auto accepted = [&] { return counter("models_accepted"); };
  while (accepted() == 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(10ms);
    service_.report();
  }
  ASSERT_EQ(accepted(), 1u) << "the model was not accepted";
  std::size_t model_allocs = 0;
  while (seq < 4700) model_allocs += cycle(++seq, true);
  drain_until(seq);
  EXPECT_EQ(model_allocs, 0u) << "update() allocated on the real-time path (SPGP intent)";
  EXPECT_EQ(last_model_id_, 7u) << "the model was not put in use, so its path was not counted";

  // The counted cycles did the real work: walking, with heel strikes, every frame answered.
  EXPECT_TRUE(walking_);
  EXPECT_GE(counter("heel_strikes"), 6u);
  EXPECT_EQ(last_phase_seq_, seq);
}

TEST_F(GaitPhaseServiceAlloc, CounterSeesTheAllocationsOfTheStatusPath) {
  // The counter is live in this binary: report() formats its status message (a std::string),
  // which allocates.
  (void)cycle(1, false);
  test::AllocScope scope;
  service_.report();
  EXPECT_GT(scope.stop(), 0u);
}

}  // namespace
}  // namespace exo
