// exo_sim + exo_can_io (+ a stand-in controller) as real processes over the virtual CAN bus
// and shared-memory DDS: frames at 1 kHz, the safe state after the controller dies, the torque
// clamp, a drive whose heartbeat stops, and a restart of the simulator.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/rt_endpoints.hpp"
#include "exo_types/sensor_framePubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "process.hpp"
#include "rt/clock.hpp"
#include "safe_state_truth.hpp"

namespace exo {
namespace {

using test::Process;
using namespace std::chrono_literals;

constexpr double kClampNm = 40.0;

struct Rig {
  int domain = test::unique_domain_id();
  std::string dir;
  std::string sim_cfg, io_cfg, truth;

  explicit Rig(const std::string& name, const std::string& io_extra = "",
               const std::string& sim_extra = "") {
    dir = "/tmp/exo_canio_test_" + std::to_string(getpid()) + "_" + name;
    std::system(("mkdir -p " + dir).c_str());
    truth = dir + "/truth.csv";
    const std::string buses =
        "  buses:\n"
        "    actuators: {backend: virtual, virtual: {name: t" +
        std::to_string(getpid()) + name +
        "_act}}\n"
        "    sensors: {backend: virtual, virtual: {name: t" +
        std::to_string(getpid()) + name + "_sen}}\n";
    const std::string dds = "dds: {domain_id: " + std::to_string(domain) + "}\n";
    sim_cfg = dir + "/sim.yaml";
    std::ofstream(sim_cfg) << dds << "sim:\n"
                           << buses << "  ground_truth_csv: " << truth
                           << "\n  ground_truth_rate_hz: 5000\n"
                           << sim_extra;
    io_cfg = dir + "/can_io.yaml";
    std::ofstream(io_cfg) << dds << "can_io:\n"
                          << buses << "  master: {startup_grace_ms: 1500, sync_counter: true}\n"
                          << io_extra;
  }
  ~Rig() { std::system(("rm -rf " + dir).c_str()); }

  Process sim(std::vector<std::string> extra = {}) const {
    std::vector<std::string> argv = {EXO_SIM_BIN, "--config", sim_cfg, "--log-level", "warn"};
    argv.insert(argv.end(), extra.begin(), extra.end());
    return Process(argv, dir + "/sim.log");
  }
  Process can_io() const {
    return Process({EXO_CAN_IO_BIN, "--config", io_cfg, "--log-level", "info"},
                   dir + "/can_io.log");
  }
  Process commander(double amplitude) const {
    return Process({TEST_COMMANDER_BIN, "--domain", std::to_string(domain), "--amplitude",
                    std::to_string(amplitude), "--hz", "2"});
  }
};

// The test's own view of the DDS domain.
struct Observer {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::RtReader<exo::SensorFramePubSubType>> frames;
  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status;
  dds::Wakeup wake;

  explicit Observer(int domain) {
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = "observer";
    participant = std::make_unique<dds::Participant>(c);
    frames = std::make_unique<dds::RtReader<exo::SensorFramePubSubType>>(
        *participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, &wake);
    status = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, &wake);
  }

  // Waits until `service` reports `state`; returns its last message, or nullopt on timeout.
  std::optional<std::string> wait_state(exo::ServiceState state, std::chrono::milliseconds timeout,
                                        const std::string& service = "exo_can_io") {
    const auto until = std::chrono::steady_clock::now() + timeout;
    exo::ServiceStatus s;
    exo::SensorFrame f;
    while (std::chrono::steady_clock::now() < until) {
      (void)dds::Wakeup::wait_any({wake.fd()}, 50'000'000);
      wake.drain();
      while (frames->take(f)) {
      }
      while (status->take(s)) {
        if (s.service() == service && s.state() == state) return std::string(s.message().c_str());
      }
    }
    return std::nullopt;
  }
};

TEST(CanIoProcesses, SensorFramesArriveAt1kHzWithConsecutiveSeq) {
  Rig rig("rate");
  Process sim = rig.sim();
  Process io = rig.can_io();
  Observer obs(rig.domain);
  ASSERT_TRUE(obs.wait_state(exo::STATE_SAFE, 20s) || obs.wait_state(exo::STATE_CONFIGURED, 1s))
      << "exo_can_io never came up";
  // Collect 3 s of frames.
  exo::SensorFrame f;
  std::uint64_t first = 0, last = 0, count = 0, gaps = 0, regressions = 0;
  std::int64_t first_stamp = 0, last_stamp = 0;
  std::vector<double> periods_us;  // SYNC stamp to the next seq's SYNC stamp
  periods_us.reserve(4000);
  const std::int64_t start = rt::now_ns();
  while (rt::now_ns() - start < 3'000'000'000) {
    (void)dds::Wakeup::wait_any({obs.wake.fd()}, 10'000'000);
    obs.wake.drain();
    while (obs.frames->take(f)) {
      if (count == 0) {
        first = f.seq();
        first_stamp = f.source_stamp_ns();
      }
      if (count > 0) {
        if (f.seq() > last + 1) gaps += f.seq() - last - 1;
        if (f.seq() <= last) ++regressions;
        if (f.seq() == last + 1)
          periods_us.push_back(static_cast<double>(f.source_stamp_ns() - last_stamp) * 1e-3);
      }
      last = f.seq();
      last_stamp = f.source_stamp_ns();
      ++count;
    }
  }
  // SYNCs per second of exo_can_io's own clock over the frames received (the window's first
  // frames may come late, while the reader is being matched).
  const double rate =
      static_cast<double>(last - first) /
      (static_cast<double>(std::max<std::int64_t>(last_stamp - first_stamp, 1)) * 1e-9);
  ASSERT_GT(periods_us.size(), 100u) << "too few consecutive SensorFrames";
  std::sort(periods_us.begin(), periods_us.end());
  const double median_us = periods_us[periods_us.size() / 2];
  std::printf(
      "SensorFrame: %llu received, seq %llu..%llu, %.1f Hz by seq, %llu missing; SYNC period "
      "median %.1f us\n",
      static_cast<unsigned long long>(count), static_cast<unsigned long long>(first),
      static_cast<unsigned long long>(last), rate, static_cast<unsigned long long>(gaps),
      median_us);
  // The period the loop runs at, from the SYNC stamps of consecutive frames: 1 ms. The rate by
  // seq over the frames' SYNC stamps is only bounded: SYNCs exo_can_io could not send in time
  // are skipped, not sent in a burst, and a loaded machine skips many (969 Hz in a CI run of
  // session 7, 949 Hz under tests/tools/sched_noise --burst-ms 1:6 --gap-ms 5:25, 828 Hz in a
  // clean-clone run here while the VM's host was busy). A loop at another rate (500 Hz, 2 kHz)
  // fails the median; one that skips most of its cycles the rate (713 Hz in one run here).
  EXPECT_NEAR(median_us, 1000.0, 20.0);
  EXPECT_GT(rate, 500.0);
  EXPECT_EQ(regressions, 0u);
  // Best effort over shared memory on a busy 2-core machine may lose a frame now and then;
  // the loss is counted and must stay rare.
  EXPECT_LE(static_cast<double>(gaps), 0.002 * static_cast<double>(last - first))
      << gaps << " missing";
  EXPECT_TRUE(io.running());
  EXPECT_TRUE(sim.running());
}

struct KillResult {
  double after_ms = 1e9;       // from the commander's death until the drives got the safe state
  long long after_syncs = -1;  // SYNCs after the one its last command was computed for
  long long first_zero_row_after = -1;  // the same, of the first zero row (rows may skip SYNCs)
  double max_abs_nm = 0;                // largest torque command the drives ever saw
};

// Starts the loop with a commander sending +-100 N m and makes it die by SIGKILL right after
// one JointCommand whose seq it prints: the last command is known exactly, so the bound is
// checked in SYNC cycles of the sim's ground truth, free of when the test or the sim happened
// to run (killing it from outside at an unknown point of its cycle made the count vary 0..3).
KillResult kill_commander_and_measure(Rig& rig) {
  Observer obs(rig.domain);
  Process sim = rig.sim();
  // The drives listen before the first SYNC, so the sim's SYNC count is the master's seq
  // (checked below with the SYNC counter byte).
  EXPECT_TRUE(obs.wait_state(exo::STATE_ACTIVE, 20s, "exo_sim")) << "exo_sim never came up";
  Process io = rig.can_io();
  Process cmd = rig.commander(100.0);  // well above the 40 N m clamp
  EXPECT_TRUE(obs.wait_state(exo::STATE_ACTIVE, 30s)) << "exo_can_io never became operational";
  std::this_thread::sleep_for(2s);
  cmd.kill(SIGUSR1);
  const auto death = cmd.wait_for_line("\"sigkill\"", 5s);
  EXPECT_TRUE(death.has_value()) << "the commander did not report its last command";
  EXPECT_EQ(cmd.wait(5s), 128 + SIGKILL);
  std::this_thread::sleep_for(500ms);
  EXPECT_TRUE(obs.wait_state(exo::STATE_SAFE, 5s)) << "safe state not reported";
  sim.kill(SIGTERM);
  (void)sim.wait(10s);
  KillResult r;
  if (!death) return r;
  unsigned long long last_seq = 0;
  long long death_ns = 0;
  EXPECT_EQ(std::sscanf(death->c_str(), "{\"event\":\"sigkill\",\"seq\":%llu,\"mono_ns\":%lld}",
                        &last_seq, &death_ns),
            2)
      << *death;
  const test::SafeStateAtDrives s = test::safe_state_after_last_command(rig.truth, last_seq);
  EXPECT_GT(s.rows, 1000u);
  EXPECT_EQ(s.misaligned, 0u) << "the sim's SYNC count is not the master's seq";
  EXPECT_TRUE(s.saw_torque) << "the commander's torque never reached the drives";
  EXPECT_GE(s.safe_mono_ns, 0) << "no lasting safe state after the kill";
  r.max_abs_nm = s.max_abs_nm;
  if (s.safe_mono_ns >= 0) {
    r.after_ms = static_cast<double>(s.safe_mono_ns - death_ns) / 1e6;
    r.after_syncs = s.after_syncs;
    r.first_zero_row_after = s.first_zero_row_after;
  }
  EXPECT_TRUE(s.exact) << "the ground truth has no last_torque_sync column";
  return r;
}

// The bound is in SYNC cycles, not milliseconds: how fast the watchdog acts is the logic's
// business; how late a process runs on a busy machine is the scheduler's (reported anyway).
TEST(CanIoProcesses, KilledControllerLeadsToSafeStateAndTorqueNeverExceedsClamp) {
  Rig rig("kill");
  const KillResult r = kill_commander_and_measure(rig);
  std::printf(
      "default (command_timeout_cycles 2): safe state at the drives %lld SYNCs (%.2f ms) after "
      "its last command (first zero row +%lld); max |torque| %.3f N m\n",
      r.after_syncs, r.after_ms, r.first_zero_row_after, r.max_abs_nm);
  EXPECT_LE(r.max_abs_nm, kClampNm);
  // The last command (for frame N) drives SYNC N+1; one late command is tolerated (the DDS
  // chain's tail), so it may also drive SYNC N+2; SYNC N+3 gets the safe state.
  EXPECT_LE(r.after_syncs, 3);
}

TEST(CanIoProcesses, StrictWatchdogGivesSafeStateWithinTwoPeriods) {
  Rig rig("strict", "  safety: {command_timeout_cycles: 1}\n");
  const KillResult r = kill_commander_and_measure(rig);
  std::printf(
      "strict (command_timeout_cycles 1): safe state at the drives %lld SYNCs (%.2f ms) after "
      "its last command (first zero row +%lld); max |torque| %.3f N m\n",
      r.after_syncs, r.after_ms, r.first_zero_row_after, r.max_abs_nm);
  EXPECT_LE(r.max_abs_nm, kClampNm);
  // The last command (for frame N) drives SYNC N+1; SYNC N+2 gets the safe state.
  EXPECT_LE(r.after_syncs, 2);
}

TEST(CanIoProcesses, StoppedDriveHeartbeatIsAFaultInServiceStatus) {
  Rig rig("heartbeat");
  Process sim = rig.sim({"--fault", "heartbeat_stop,at_s=4,node=2"});
  Process io = rig.can_io();
  Observer obs(rig.domain);
  const auto msg = obs.wait_state(exo::STATE_FAULT, 20s);
  ASSERT_TRUE(msg.has_value()) << "exo_can_io did not report a fault";
  EXPECT_NE(msg->find("node 2 missing"), std::string::npos) << *msg;
  EXPECT_TRUE(io.running());
  std::ifstream log(rig.dir + "/can_io.log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("event=state state=4"), std::string::npos) << "fault not in the log";
}

TEST(CanIoProcesses, CanIoSurvivesARestartOfTheSimulator) {
  Rig rig("restart");
  auto sim = std::make_unique<Process>(rig.sim());
  Process io = rig.can_io();
  Observer obs(rig.domain);
  Process cmd = rig.commander(5.0);
  ASSERT_TRUE(obs.wait_state(exo::STATE_ACTIVE, 30s)) << "never operational";
  sim->kill(SIGKILL);
  (void)sim->wait(5s);
  sim.reset();
  EXPECT_TRUE(obs.wait_state(exo::STATE_FAULT, 10s)) << "the lost simulator was not a fault";
  sim = std::make_unique<Process>(rig.sim());
  EXPECT_TRUE(obs.wait_state(exo::STATE_ACTIVE, 30s)) << "did not recover after the restart";
  EXPECT_TRUE(io.running()) << "exo_can_io died";
}

}  // namespace
}  // namespace exo
