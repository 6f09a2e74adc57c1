// ImpedanceCore, the per-cycle logic of exo_impedance without DDS: one command per SensorFrame
// keyed by seq, the late-trajectory fallback (newest trajectory, then the hold) within the
// configured wait, zero torque when SensorFrame stops and the bumpless return, SAC without a
// trajectory, restarts of the sequence, and no allocation in any of it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <vector>

#include "alloc_counter.hpp"
#include "impedance_core.hpp"

namespace exo::impedance {
namespace {

constexpr std::int64_t kUs = 1'000;
constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 10'000 * kMs;  // an arbitrary CLOCK_MONOTONIC start

// Frame seq n: SYNC at kT0 + n ms, arriving here 100 us later; a slow walk of the joints.
FrameSample frame(std::uint64_t seq, std::int64_t arrival_delay_ns = 100 * kUs) {
  FrameSample f;
  f.seq = seq;
  f.stamp_ns = kT0 + static_cast<std::int64_t>(seq) * kMs;
  f.arrival_ns = f.stamp_ns + arrival_delay_ns;
  const double t = static_cast<double>(seq) * 1e-3;
  for (int j = 0; j < 4; ++j) {
    f.measured.q_rad(j) = 0.3 + 0.2 * std::sin(6.0 * t + j);
    f.measured.qd_rad_s(j) = 1.2 * std::cos(6.0 * t + j);
  }
  return f;
}

// Its DesiredTrajectory, arriving `delay` after the SYNC: close to the measured motion.
TrajectorySample trajectory(std::uint64_t seq, std::int64_t arrival_delay_ns = 300 * kUs) {
  const FrameSample f = frame(seq);
  TrajectorySample t;
  t.seq = seq;
  t.stamp_ns = f.stamp_ns;
  t.arrival_ns = f.stamp_ns + arrival_delay_ns;
  t.reference.q_d_rad = f.measured.q_rad.array() + 0.02;
  t.reference.qd_d_rad_s = f.measured.qd_rad_s;
  t.reference.kp_nm_rad.setConstant(100.0);
  t.reference.kd_nms_rad.setConstant(10.0);
  return t;
}

ImpedanceConfig default_config() { return ImpedanceConfig{}; }

// Runs the core as the service would: samples in at their arrival, step() at every arrival and
// every deadline it asks for, up to `until`. Collects the commands.
struct Driver {
  ImpedanceCore core;
  std::vector<Command> out;

  explicit Driver(const ImpedanceConfig& c = default_config()) : core(c) {}

  void run_until(std::int64_t until) {
    for (;;) {
      const std::int64_t d = core.next_deadline_ns();
      if (d < 0 || d > until) break;
      collect(d);
    }
    collect(until);
  }
  void collect(std::int64_t now) {
    for (const Command& c : core.step(now)) out.push_back(c);
  }
  void frame_at(const FrameSample& f) {
    run_until(f.arrival_ns);
    core.on_frame(f);
    collect(f.arrival_ns);
  }
  void trajectory_at(const TrajectorySample& t) {
    run_until(t.arrival_ns);
    core.on_trajectory(t);
    collect(t.arrival_ns);
  }
  // A trajectory before the first frame, as when exo_trajectory runs already: frames then wait
  // for theirs (with none within the age limit they would go to the hold at once).
  void prime() { trajectory_at(trajectory(0, -1 * kMs)); }
};

TEST(ImpedanceCore, MatchedFrameAndTrajectoryGiveOneCommandWithTheirSeqAndStamp) {
  Driver d;
  d.core.on_trajectory(trajectory(6, 0));
  d.frame_at(frame(7));
  EXPECT_TRUE(d.out.empty()) << "commanded before the trajectory or the wait";
  EXPECT_EQ(d.core.next_deadline_ns(), frame(7).arrival_ns + 500 * kUs);
  d.trajectory_at(trajectory(7));
  ASSERT_EQ(d.out.size(), 1u);
  EXPECT_EQ(d.out[0].seq, 7u);
  EXPECT_EQ(d.out[0].stamp_ns, frame(7).stamp_ns);
  EXPECT_EQ(d.out[0].basis, Basis::kMatched);
  EXPECT_EQ(d.out[0].mode, control::ControlMode::kImpedance);
  EXPECT_TRUE(d.out[0].torque_nm.allFinite());
  EXPECT_EQ(d.core.state(), CoreState::kTracking);
  EXPECT_EQ(d.core.counters().matched, 1u);
  // Nothing more is due, ever, but the sensor timeout.
  EXPECT_EQ(d.core.next_deadline_ns(), frame(7).arrival_ns + 10 * kMs);
}

TEST(ImpedanceCore, TrajectoryBeforeItsFrameIsMatchedWhenTheFrameArrives) {
  Driver d;
  d.trajectory_at(trajectory(3, 50 * kUs));
  EXPECT_TRUE(d.out.empty()) << "no frame was ever seen: nothing to command";
  d.frame_at(frame(3, 80 * kUs));
  ASSERT_EQ(d.out.size(), 1u);
  EXPECT_EQ(d.out[0].basis, Basis::kMatched);
}

TEST(ImpedanceCore, EveryFrameIsCommandedWithinTheWaitWhateverTheTrajectoryDoes) {
  Driver d;
  d.prime();
  for (std::uint64_t s = 1; s <= 100; ++s) {
    d.frame_at(frame(s));
    // Every third trajectory comes 800 us after its frame (after the wait), every seventh
    // never.
    if (s % 7 == 0) continue;
    d.trajectory_at(trajectory(s, s % 3 == 0 ? 900 * kUs : 300 * kUs));
  }
  d.run_until(frame(101).arrival_ns);
  ASSERT_EQ(d.out.size(), 100u);
  for (std::size_t i = 0; i < d.out.size(); ++i) {
    const Command& c = d.out[i];
    EXPECT_EQ(c.seq, i + 1) << "one command per frame, in order";
    EXPECT_EQ(c.stamp_ns, frame(c.seq).stamp_ns);
    EXPECT_EQ(c.basis,
              (c.seq % 3 == 0 || c.seq % 7 == 0) ? Basis::kTrajectoryReused : Basis::kMatched)
        << "seq " << c.seq;
  }
  const CoreCounters& k = d.core.counters();
  EXPECT_EQ(k.trajectory_late, k.trajectory_reused);
  EXPECT_GT(k.trajectories_after_command, 0u) << "the late ones came after their command";
  EXPECT_EQ(k.hold, 0u);
}

TEST(ImpedanceCore, LateCommandLeavesExactlyWhenTheWaitRunsOut) {
  ImpedanceConfig c = default_config();
  c.trajectory_wait_ns = 450 * kUs;
  ImpedanceCore core(c);
  core.on_frame(frame(1));
  core.on_trajectory(trajectory(1));
  ASSERT_EQ(core.step(frame(1).arrival_ns + 300 * kUs).size(), 1u);
  const FrameSample f2 = frame(2);
  core.on_frame(f2);
  EXPECT_TRUE(core.step(f2.arrival_ns).empty());
  EXPECT_EQ(core.next_deadline_ns(), f2.arrival_ns + 450 * kUs);
  EXPECT_TRUE(core.step(f2.arrival_ns + 449 * kUs).empty());
  const auto late = core.step(f2.arrival_ns + 450 * kUs);
  ASSERT_EQ(late.size(), 1u);
  EXPECT_EQ(late[0].seq, 2u);
  EXPECT_EQ(late[0].basis, Basis::kTrajectoryReused);
  EXPECT_EQ(core.state(), CoreState::kBridging);
}

TEST(ImpedanceCore, StoppedTrajectoriesGiveTheNewestForThreeCyclesThenTheHold) {
  Driver d;
  d.prime();
  for (std::uint64_t s = 1; s <= 20; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  for (std::uint64_t s = 21; s <= 60; ++s) {
    d.frame_at(frame(s));
    // Once no trajectory is within the age limit, the hold is commanded on arrival.
    if (s >= 24) {
      EXPECT_EQ(d.out.size(), s) << "the hold waited";
    }
  }
  d.run_until(frame(61).arrival_ns);
  ASSERT_EQ(d.out.size(), 60u);
  for (std::uint64_t s = 21; s <= 23; ++s) {
    EXPECT_EQ(d.out[s - 1].basis, Basis::kTrajectoryReused) << s;
    EXPECT_EQ(d.out[s - 1].mode, control::ControlMode::kImpedance) << s;
  }
  for (std::uint64_t s = 24; s <= 60; ++s) {
    EXPECT_EQ(d.out[s - 1].basis, Basis::kHold) << s;
    EXPECT_EQ(d.out[s - 1].mode, control::ControlMode::kHold) << s;
    EXPECT_EQ(d.out[s - 1].seq, s);
  }
  EXPECT_EQ(d.core.state(), CoreState::kHold);
  EXPECT_EQ(d.core.counters().hold, 37u);
  EXPECT_EQ(d.core.counters().hold_entries, 1u);
  EXPECT_EQ(d.core.newest_trajectory_seq(), 20u);
  // The switch to the hold is bumpless: no step above the switch rate between commands.
  const double rate = d.core.config().control.switch_rate_nm_s;
  for (std::uint64_t s = 22; s <= 60; ++s) {
    const double step = (d.out[s - 1].torque_nm - d.out[s - 2].torque_nm).cwiseAbs().maxCoeff();
    EXPECT_LE(step, rate * 1e-3 + 1.0) << "torque step at seq " << s;
  }

  // Trajectories return: frame 61 was held on arrival, its trajectory is taken for frame 62,
  // which waits for its own again.
  d.frame_at(frame(61));
  d.trajectory_at(trajectory(61));
  ASSERT_EQ(d.out.size(), 61u);
  EXPECT_EQ(d.out.back().basis, Basis::kHold);
  d.frame_at(frame(62));
  EXPECT_EQ(d.out.size(), 61u) << "trajectories flow again: the frame waits for its own";
  d.trajectory_at(trajectory(62));
  ASSERT_EQ(d.out.size(), 62u);
  EXPECT_EQ(d.out.back().basis, Basis::kMatched);
  EXPECT_EQ(d.out.back().mode, control::ControlMode::kImpedance);
  EXPECT_EQ(d.core.state(), CoreState::kTracking);
}

TEST(ImpedanceCore, NoTrajectoryAtAllMeansTheHoldAtOnce) {
  Driver d;
  d.frame_at(frame(1));  // nothing to wait for: no trajectory has ever come
  ASSERT_EQ(d.out.size(), 1u);
  EXPECT_EQ(d.out[0].basis, Basis::kHold);
  EXPECT_EQ(d.out[0].mode, control::ControlMode::kHold);
  EXPECT_EQ(d.core.state(), CoreState::kHold);
}

TEST(ImpedanceCore, NewerTrajectoryResolvesAPendingOlderFrameAtOnce) {
  Driver d;
  d.frame_at(frame(1));
  d.trajectory_at(trajectory(1));
  // Frame 2's trajectory is lost; frame 3 and its trajectory come before frame 2's wait ends
  // (a late real-time thread sees them together).
  ImpedanceCore& core = d.core;
  core.on_frame(frame(2));
  core.on_frame(frame(3));
  core.on_trajectory(trajectory(3));
  d.collect(frame(2).arrival_ns + 200 * kUs);  // before frame 2's wait runs out
  ASSERT_EQ(d.out.size(), 3u);
  EXPECT_EQ(d.out[1].seq, 2u);
  EXPECT_EQ(d.out[1].basis, Basis::kTrajectoryReused);  // with trajectory 3
  EXPECT_EQ(d.out[2].seq, 3u);
  EXPECT_EQ(d.out[2].basis, Basis::kMatched);
}

TEST(ImpedanceCore, TrajectoryWhoseFrameIsLostUsesTheLatestFrameAfterTheFrameWait) {
  Driver d;
  d.frame_at(frame(1));
  d.trajectory_at(trajectory(1));
  // Frame 2 never arrives here; its trajectory does.
  const TrajectorySample t2 = trajectory(2);
  d.trajectory_at(t2);
  EXPECT_EQ(d.out.size(), 1u) << "waits frame_wait for the frame";
  EXPECT_EQ(d.core.next_deadline_ns(), t2.arrival_ns + 100 * kUs);
  d.run_until(t2.arrival_ns + 100 * kUs);
  ASSERT_EQ(d.out.size(), 2u);
  EXPECT_EQ(d.out[1].seq, 2u);
  EXPECT_EQ(d.out[1].stamp_ns, t2.stamp_ns);
  EXPECT_EQ(d.out[1].basis, Basis::kFrameReused);
  // If the frame comes after all, it gives no second command.
  d.frame_at(frame(2, 500 * kUs));
  d.run_until(frame(2).stamp_ns + 2 * kMs);
  EXPECT_EQ(d.out.size(), 2u);
  EXPECT_EQ(d.core.counters().frames_after_command, 1u);
}

TEST(ImpedanceCore, TrajectoryTooFarAheadOfTheLastFrameIsNotCommanded) {
  Driver d;
  d.frame_at(frame(1));
  d.trajectory_at(trajectory(1));
  d.trajectory_at(trajectory(5));  // frames 2..5 lost: 4 > max_frame_age_cycles
  d.run_until(trajectory(5).arrival_ns + 1 * kMs);
  EXPECT_EQ(d.out.size(), 1u);
  EXPECT_EQ(d.core.counters().trajectories_unused, 1u);
}

TEST(ImpedanceCore, DuplicateAndOlderFramesNeverGiveASecondCommand) {
  Driver d;
  d.prime();
  for (std::uint64_t s = 1; s <= 5; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  d.frame_at(frame(5, 900 * kUs));  // a duplicate
  d.frame_at(frame(3, 950 * kUs));  // an old one, late
  d.trajectory_at(trajectory(4, 990 * kUs));
  d.run_until(frame(5).stamp_ns + 3 * kMs);
  ASSERT_EQ(d.out.size(), 5u);
  std::set<std::uint64_t> seqs;
  for (const Command& c : d.out) EXPECT_TRUE(seqs.insert(c.seq).second) << c.seq;
  EXPECT_EQ(d.core.counters().frames_after_command, 2u);
  EXPECT_EQ(d.core.counters().trajectories_after_command, 1u);
}

TEST(ImpedanceCore, StoppedSensorFramesGiveZeroTorqueAndTheReturnRampsInFromZero) {
  ImpedanceConfig c = default_config();
  c.control.switch_rate_nm_s = 200.0;
  Driver d(c);
  for (std::uint64_t s = 1; s <= 400; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  const double before = d.out.back().torque_nm.cwiseAbs().maxCoeff();
  ASSERT_GT(before, 1.0) << "the test needs a torque to lose";
  // No frame from 401 on: nothing is commanded, the sensor timeout fires 10 ms after the last.
  const std::int64_t timeout_at = frame(400).arrival_ns + 10 * kMs;
  EXPECT_EQ(d.core.next_deadline_ns(), timeout_at);
  d.run_until(timeout_at - 1);
  EXPECT_EQ(d.core.state(), CoreState::kTracking);
  d.run_until(timeout_at);
  EXPECT_EQ(d.core.state(), CoreState::kSensorTimeout);
  EXPECT_EQ(d.core.counters().sensor_timeouts, 1u);
  EXPECT_EQ(d.out.size(), 400u) << "nothing to answer while frames are missing";
  EXPECT_EQ(d.core.controller().command().torque_nm.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(d.core.controller().requested_mode(), control::ControlMode::kZeroTorque);
  EXPECT_EQ(d.core.next_deadline_ns(), -1);

  // Frames (and trajectories) return 50 ms later: the torque ramps in from zero.
  for (std::uint64_t s = 450; s <= 800; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  ASSERT_EQ(d.out.size(), 400u + 351u);
  const double rate_per_cycle = 200.0 * 1e-3;
  EXPECT_LE(d.out[400].torque_nm.cwiseAbs().maxCoeff(), rate_per_cycle + 1e-9)
      << "the first command after the return starts from zero";
  for (std::size_t i = 401; i < d.out.size(); ++i) {
    const double step = (d.out[i].torque_nm - d.out[i - 1].torque_nm).cwiseAbs().maxCoeff();
    EXPECT_LE(step, rate_per_cycle + 0.5) << "seq " << d.out[i].seq;
  }
  EXPECT_EQ(d.out.back().mode, control::ControlMode::kImpedance);
  EXPECT_GT(d.out.back().torque_nm.cwiseAbs().maxCoeff(), 1.0) << "the torque came back";
  EXPECT_EQ(d.core.state(), CoreState::kTracking);
}

TEST(ImpedanceCore, SensorTimeoutIsTheConfiguredTime) {
  ImpedanceConfig c = default_config();
  c.sensor_timeout_ns = 3 * kMs;
  Driver d(c);
  d.frame_at(frame(1));
  d.trajectory_at(trajectory(1));
  d.run_until(frame(1).arrival_ns + 3 * kMs - 1);
  EXPECT_NE(d.core.state(), CoreState::kSensorTimeout);
  d.run_until(frame(1).arrival_ns + 3 * kMs);
  EXPECT_EQ(d.core.state(), CoreState::kSensorTimeout);
}

TEST(ImpedanceCore, RestartedSequenceIsAcceptedAndCounted) {
  Driver d;
  d.core.on_trajectory(trajectory(999, 0));
  for (std::uint64_t s = 1000; s <= 1010; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  // exo_can_io restarted: seq from 1 again, frames keep coming.
  FrameSample f = frame(1);
  f.arrival_ns = frame(1011).arrival_ns;
  TrajectorySample t = trajectory(1);
  t.arrival_ns = f.arrival_ns + 200 * kUs;
  d.frame_at(f);
  d.trajectory_at(t);
  // The new sequence's first frame has no trajectory of its sequence yet: the hold, at once.
  ASSERT_EQ(d.out.size(), 12u);
  EXPECT_EQ(d.out.back().seq, 1u);
  EXPECT_EQ(d.out.back().basis, Basis::kHold);
  EXPECT_EQ(d.core.counters().seq_restarts, 1u);
  FrameSample f2 = frame(2);
  f2.arrival_ns = f.arrival_ns + 1 * kMs;
  TrajectorySample t2 = trajectory(2);
  t2.arrival_ns = f2.arrival_ns + 200 * kUs;
  d.frame_at(f2);
  d.trajectory_at(t2);
  ASSERT_EQ(d.out.size(), 13u);
  EXPECT_EQ(d.out.back().seq, 2u);
  EXPECT_EQ(d.out.back().basis, Basis::kMatched);
}

TEST(ImpedanceCore, SacCommandsEveryFrameOnArrivalWithoutATrajectory) {
  ImpedanceConfig c = default_config();
  c.control.controller = control::ControlMode::kSac;
  Driver d(c);
  for (std::uint64_t s = 1; s <= 10; ++s) {
    d.frame_at(frame(s));
    ASSERT_EQ(d.out.size(), s);
    EXPECT_EQ(d.out.back().seq, s);
    EXPECT_EQ(d.out.back().basis, Basis::kSac);
    EXPECT_EQ(d.out.back().mode, control::ControlMode::kSac);
  }
  d.trajectory_at(trajectory(10));
  EXPECT_EQ(d.out.size(), 10u);
  EXPECT_EQ(d.core.state(), CoreState::kTracking);
}

TEST(ImpedanceCore, TorqueLimitsOfTheConfigAreApplied) {
  ImpedanceConfig c = default_config();
  c.control.torque_limit_nm.setConstant(2.0);
  Driver d(c);
  for (std::uint64_t s = 1; s <= 400; ++s) {
    d.frame_at(frame(s));
    TrajectorySample t = trajectory(s);
    t.reference.q_d_rad.array() += 0.5;  // a large error: far more than 2 N m asked
    d.trajectory_at(t);
  }
  double max_abs = 0.0;
  for (const Command& cmd : d.out) max_abs = std::max(max_abs, cmd.torque_nm.cwiseAbs().maxCoeff());
  EXPECT_LE(max_abs, 2.0);
  EXPECT_GT(max_abs, 1.9);
  EXPECT_GT(d.core.control_counters().saturated_cycles, 0u);
}

TEST(ImpedanceCore, CountersSurviveTheControllerResetOfASensorTimeout) {
  Driver d;
  for (std::uint64_t s = 1; s <= 5; ++s) {
    d.frame_at(frame(s));
    d.trajectory_at(trajectory(s));
  }
  const std::uint64_t cycles = d.core.control_counters().cycles;
  d.run_until(frame(5).arrival_ns + 20 * kMs);
  ASSERT_EQ(d.core.state(), CoreState::kSensorTimeout);
  EXPECT_EQ(d.core.control_counters().cycles, cycles);
}

void* volatile g_sink = nullptr;

TEST(ImpedanceCoreAllocation, CounterSeesAnAllocation) {
  test::AllocScope scope;
  g_sink = ::operator new(16);
  ::operator delete(g_sink);
  EXPECT_GE(scope.stop(), 1u);
}

TEST(ImpedanceCoreAllocation, NothingAllocatesInAnyPath) {
  ImpedanceCore core{default_config()};  // set-up allocates; the cycles below may not
  std::vector<FrameSample> frames;
  std::vector<TrajectorySample> trajectories;
  for (std::uint64_t s = 1; s <= 6000; ++s) {
    frames.push_back(frame(s));
    trajectories.push_back(trajectory(s, s % 5 == 0 ? 1400 * kUs : 300 * kUs));
  }
  std::size_t commands = 0;
  test::AllocScope scope;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::uint64_t s = frames[i].seq;
    const bool frames_stopped = s % 2000 > 1900;       // sensor timeouts and returns
    const bool trajectories_stopped = s % 1000 > 900;  // the hold and back
    if (!frames_stopped && s % 97 != 0) core.on_frame(frames[i]);
    commands += core.step(frames[i].arrival_ns).size();
    if (!trajectories_stopped && s % 89 != 0) {
      TrajectorySample t = trajectories[i];
      if (s % 83 == 0) t.reference.kp_nm_rad(1) = std::nan("");
      core.on_trajectory(t);
      commands += core.step(t.arrival_ns).size();
    }
    const std::int64_t d = core.next_deadline_ns();
    if (d >= 0 && d < frames[i].stamp_ns + 1 * kMs) commands += core.step(d).size();
  }
  const std::size_t allocations = scope.stop();
  EXPECT_EQ(allocations, 0u);
  const CoreCounters& k = core.counters();
  EXPECT_GT(commands, 5000u);
  EXPECT_GT(k.hold, 0u);
  EXPECT_GT(k.trajectory_reused, 0u);
  EXPECT_GT(k.frame_reused, 0u);
  EXPECT_GE(k.sensor_timeouts, 2u);
  EXPECT_GT(core.control_counters().rejected_references, 0u);
}

}  // namespace
}  // namespace exo::impedance
