// ImpedanceService::update() over real shared-memory DDS in one process: one JointCommand per
// SensorFrame with its seq, stamp and mode, the hold when a DesiredTrajectory is missing (the
// timerfd wakes the loop), and no allocation in update() while doing it.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "alloc_counter.hpp"
#include "dds/endpoints.hpp"
#include "impedance_service.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo::impedance {
namespace {

class ImpedanceServiceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dds::DdsConfig c;
    c.domain_id = test::unique_domain_id();
    c.participant_name = "impedance_service_test";
    c.transport = dds::Transport::kSharedMemory;
    participant_ = std::make_unique<dds::Participant>(c);
    ctx_.logger = spdlog::default_logger();
    ctx_.participant = participant_.get();
    ctx_.status = &board_;
    ctx_.rt_log = &rt_log_;
    ctx_.wakeup = &wakeup_;
    ctx_.publisher = &publisher_;
    // The sensor timeout far above the test's own pauses: this thread writes each frame, and
    // a CI run descheduled it for more than the deployed 10 ms between two frames, which the
    // service rightly took for stopped sensors (frame 786 never commanded). The timeout has
    // its own tests (ImpedanceCore.SensorTimeout*, ImpedanceProcesses.StoppedSensorFrames*).
    const config::Document doc =
        config::Document::from_string("impedance: {sensor_timeout_ms: 1000}\n");
    service_.load_config(doc.root(), {});
    doc.finish();
    service_.configure(ctx_);
    publisher_.start();
    spec_ = service_.loop_spec();
    frames_ = std::make_unique<dds::Writer<exo::SensorFramePubSubType>>(
        *participant_, dds::topics::kSensorFrame, dds::TopicClass::kRealTime);
    trajectories_ = std::make_unique<dds::Writer<exo::DesiredTrajectoryPubSubType>>(
        *participant_, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime);
    commands_ = std::make_unique<dds::Reader<exo::JointCommandPubSubType>>(
        *participant_, dds::topics::kJointCommand, dds::TopicClass::kRealTime);
    for (int i = 0; i < 500 && (frames_->counters().readers_matched.load() == 0 ||
                                trajectories_->counters().readers_matched.load() == 0 ||
                                commands_->counters().writers_matched.load() == 0);
         ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  void TearDown() override {
    commands_.reset();
    trajectories_.reset();
    frames_.reset();
    publisher_.stop();
    service_.shutdown();
  }

  // One cycle: a frame (and its trajectory unless `with_trajectory` is false) in, update()
  // on every wake-up of the loop's fds until it has commanded the frame, the command out.
  // Returns the allocations made inside update().
  std::size_t cycle(std::uint64_t seq, bool with_trajectory, bool count_allocations) {
    frame_.seq(seq);
    frame_.source_stamp_ns(rt::now_ns());
    for (std::size_t j = 0; j < 4; ++j) {
      frame_.q_rad()[j] = 0.3;
      frame_.qd_rad_s()[j] = 0.1;
    }
    (void)frames_->write(frame_);
    if (with_trajectory) {
      trajectory_.seq(seq);
      trajectory_.source_stamp_ns(frame_.source_stamp_ns());
      for (std::size_t j = 0; j < 4; ++j) {
        trajectory_.q_d_rad()[j] = 0.35;
        trajectory_.kp_nm_per_rad()[j] = 100.0;
        trajectory_.kd_nm_s_per_rad()[j] = 10.0;
      }
      (void)trajectories_->write(trajectory_);
    }
    std::size_t allocations = 0;
    const std::int64_t give_up = rt::now_ns() + 2'000'000'000;
    bool commanded = false;
    while (!commanded && rt::now_ns() < give_up) {
      (void)dds::Wakeup::wait_any({wakeup_.fd(), spec_.extra_fds.at(0)}, 10'000'000);
      wakeup_.drain();
      std::int64_t stamp = -1;
      if (count_allocations) {
        test::AllocScope scope;
        stamp = service_.update(rt::now_ns());
        allocations += scope.stop();
      } else {
        stamp = service_.update(rt::now_ns());
      }
      commanded = stamp == frame_.source_stamp_ns();
    }
    EXPECT_TRUE(commanded) << "frame " << seq << " was never commanded; sensor timeouts "
                           << service_.core().counters().sensor_timeouts;
    exo::JointCommand cmd;
    while (rt::now_ns() < give_up && last_command_.seq() != seq) {
      if (commands_->take(cmd)) {
        last_command_ = cmd;
        ++received_;
      } else {
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
    EXPECT_EQ(last_command_.seq(), seq);
    EXPECT_EQ(last_command_.source_stamp_ns(), frame_.source_stamp_ns());
    return allocations;
  }

  std::unique_ptr<dds::Participant> participant_;
  service::StatusBoard board_;
  logging::RtLog rt_log_;
  dds::Wakeup wakeup_;
  dds::PublisherThread publisher_;
  service::Context ctx_;
  ImpedanceService service_;
  service::LoopSpec spec_;
  std::unique_ptr<dds::Writer<exo::SensorFramePubSubType>> frames_;
  std::unique_ptr<dds::Writer<exo::DesiredTrajectoryPubSubType>> trajectories_;
  std::unique_ptr<dds::Reader<exo::JointCommandPubSubType>> commands_;
  exo::SensorFrame frame_;
  exo::DesiredTrajectory trajectory_;
  exo::JointCommand last_command_;
  std::uint64_t received_ = 0;
};

TEST_F(ImpedanceServiceTest, CommandsEveryFrameWithItsSeqAndModeAndUpdateAllocatesNothing) {
  for (std::uint64_t s = 1; s <= 100; ++s) (void)cycle(s, true, false);
  EXPECT_EQ(last_command_.mode(), exo::MODE_IMPEDANCE);
  std::size_t allocations = 0;
  for (std::uint64_t s = 101; s <= 1100; ++s) {
    // Every 50th frame without a trajectory for 10 cycles: the newest is reused, then the hold.
    const bool with_trajectory = (s / 10) % 5 != 0;
    allocations += cycle(s, with_trajectory, true);
    if (s == 109) {
      EXPECT_EQ(last_command_.mode(), exo::MODE_HOLD);
    }
    if (s == 115) {
      EXPECT_EQ(last_command_.mode(), exo::MODE_IMPEDANCE);
    }
  }
  EXPECT_EQ(allocations, 0u) << "update() allocated on the real-time path";
  EXPECT_EQ(service_.core().counters().commands, 1100u);
  EXPECT_GT(service_.core().counters().hold, 0u);
  EXPECT_GT(service_.core().counters().trajectory_reused, 0u);
  EXPECT_EQ(received_, 1100u);
}

TEST_F(ImpedanceServiceTest, AllocationCounterSeesAnAllocation) {
  test::AllocScope scope;
  int* volatile p = new int(3);  // volatile: the compiler may not elide the allocation
  const std::size_t n = scope.stop();
  delete p;
  EXPECT_EQ(n, 1u);
}

}  // namespace
}  // namespace exo::impedance
