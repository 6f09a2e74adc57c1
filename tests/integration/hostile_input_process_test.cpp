// Bad input on every input topic of the loop (issue 10, "Reliability campaign"): each service
// runs as a real process; the test feeds it good samples at 1 kHz and, in between, hostile ones
// (NaN, +-inf, out-of-range values, wrong sequence sizes, a repeated seq, a seq going back or
// far ahead). For each topic it asserts that
//   (a) the rejection is counted in the service's ServiceStatus,
//   (b) its output never carries a non-finite or out-of-range value (exo_can_io: the torque
//       applied at the drives, exo_sim's ground truth, stays finite and within the clamp),
//   (c) it runs normally afterwards (outputs for the good samples, state active).
// A table (topic, bad input, rejected count, worst output) goes to stdout for
// docs/reliability.md. EXO_TEST_KEEP=1 keeps the logs; HOSTILE_DEBUG=1 prints every
// ServiceStatus the test receives (stderr).

#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/joints.hpp"
#include "dds/endpoints.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/intent_estimatePubSubTypes.h"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "ground_truth_csv.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using test::Process;
using namespace std::chrono_literals;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 2.0 * std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// The report table.

struct Row {
  std::string topic, bad_input, rejected, worst_output;
};

std::vector<Row>& table() {
  static std::vector<Row> rows;
  return rows;
}

class TableEnvironment final : public ::testing::Environment {
 public:
  void TearDown() override {
    if (table().empty()) return;
    std::size_t w[3] = {5, 9, 8};
    for (const Row& r : table()) {
      w[0] = std::max(w[0], r.topic.size());
      w[1] = std::max(w[1], r.bad_input.size());
      w[2] = std::max(w[2], r.rejected.size());
    }
    auto line = [&](const std::string& a, const std::string& b, const std::string& c,
                    const std::string& d) {
      std::printf("| %-*s | %-*s | %-*s | %s |\n", static_cast<int>(w[0]), a.c_str(),
                  static_cast<int>(w[1]), b.c_str(), static_cast<int>(w[2]), c.c_str(), d.c_str());
    };
    std::printf("\nhostile input: what each service did\n");
    line("topic -> service", "bad input", "rejected (ServiceStatus)", "worst output");
    line(std::string(w[0], '-'), std::string(w[1], '-'), std::string(w[2], '-'), "---");
    for (const Row& r : table()) line(r.topic, r.bad_input, r.rejected, r.worst_output);
    std::fflush(stdout);
  }
};
[[maybe_unused]] const auto* const kTableEnvironment =
    ::testing::AddGlobalTestEnvironment(new TableEnvironment());  // owned by gtest

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// ---------------------------------------------------------------------------------------------
// Processes and configuration.

struct Rig {
  int domain = test::unique_domain_id();
  std::string dir, common, buses, truth;

  explicit Rig(const std::string& name) {
    dir = "/tmp/exo_hostile_test_" + std::to_string(getpid()) + "_" + name;
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    truth = dir + "/truth.csv";
    const std::string tag = "h" + std::to_string(getpid()) + name;
    buses = "  buses:\n    actuators: {backend: virtual, virtual: {name: " + tag +
            "_act}}\n    sensors: {backend: virtual, virtual: {name: " + tag + "_sen}}\n";
    // A short status period: a verdict shows within a fraction of a second.
    common = "dds: {domain_id: " + std::to_string(domain) + "}\nstatus: {period_s: 0.1}\n";
  }
  // EXO_TEST_KEEP=1 keeps the configurations and logs.
  ~Rig() {
    if (std::getenv("EXO_TEST_KEEP") == nullptr) std::system(("rm -rf " + dir).c_str());
  }

  std::string write(const std::string& file, const std::string& text) const {
    const std::string path = dir + "/" + file;
    std::ofstream(path) << text;
    return path;
  }
  // `name` is also the file in deploy/config/ whose real-time settings the service runs with.
  // Where permitted, the whole process (DDS's threads too) runs SCHED_FIFO at its priority, as
  // in the other process tests: whatever else runs on this 2-core machine does not decide the
  // timing under test.
  Process start(const char* bin, const std::string& name, const std::string& yaml) const {
    const std::string rt =
        test::rt_line_of(std::string(EXO_SOURCE_DIR) + "/deploy/config/" + name + ".yaml");
    std::vector<std::string> argv;
    const int priority = fifo_priority(rt);
    if (priority > 0 && fifo_permitted()) {
      argv = {"/usr/bin/chrt", "-f", std::to_string(priority)};
    }
    for (const std::string& a :
         {std::string(bin), std::string("--config"), write(name + ".yaml", common + rt + yaml),
          std::string("--log-level"), std::string("info")}) {
      argv.push_back(a);
    }
    return Process(argv, dir + "/" + name + ".log");
  }
  static int fifo_priority(const std::string& rt_line) {
    const std::size_t at = rt_line.find("fifo_priority:");
    return at == std::string::npos ? 0 : std::atoi(rt_line.c_str() + at + 14);
  }
  static bool fifo_permitted() {
    static const bool permitted = [] {
      if (access("/usr/bin/chrt", X_OK) != 0) return false;
      sched_param p{};
      p.sched_priority = 1;
      if (sched_setscheduler(0, SCHED_FIFO, &p) != 0) return false;
      p.sched_priority = 0;
      (void)sched_setscheduler(0, SCHED_OTHER, &p);
      return true;
    }();
    return permitted;
  }
  std::string log(const std::string& name) const {
    return test::read_file(dir + "/" + name + ".log");
  }
};

// The test's own threads (and those of its DDS participant, created after it) SCHED_FIFO
// where permitted, below the services: a test that feeds a service at 1 kHz must not be late
// because a compiler runs beside it.
class ScopedFifo {
 public:
  explicit ScopedFifo(int priority) {
    if (!Rig::fifo_permitted()) return;
    sched_param p{};
    p.sched_priority = priority;
    applied_ = sched_setscheduler(0, SCHED_FIFO, &p) == 0;
  }
  ~ScopedFifo() {
    if (!applied_) return;
    sched_param p{};
    p.sched_priority = 0;
    (void)sched_setscheduler(0, SCHED_OTHER, &p);
  }
  ScopedFifo(const ScopedFifo&) = delete;
  ScopedFifo& operator=(const ScopedFifo&) = delete;

 private:
  bool applied_ = false;
};

// The test's side of the domain: one participant, the ServiceStatus of every service.
struct Node {
  ScopedFifo fifo{50};
  std::unique_ptr<dds::Participant> participant;
  dds::Wakeup wake;
  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status_reader;
  std::map<std::string, exo::ServiceStatus> status;

  explicit Node(int domain) {
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = "hostile_input_test";
    participant = std::make_unique<dds::Participant>(c);
    status_reader = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, nullptr);
  }
  void poll_status() {
    exo::ServiceStatus s;
    while (status_reader->take(s)) {
      if (std::getenv("HOSTILE_DEBUG") != nullptr) {
        std::fprintf(stderr, "status %s inst=%s state=%d rej=%llu n=%zu stamp=%lld\n",
                     s.service().c_str(), s.instance().c_str(), static_cast<int>(s.state()),
                     static_cast<unsigned long long>(s.rejected_samples()), s.counters().size(),
                     static_cast<long long>(s.stamp_ns()));
      }
      status[s.service().c_str()] = s;
    }
  }
  std::uint64_t counter(const std::string& service, const std::string& name) {
    poll_status();
    auto it = status.find(service);
    if (it == status.end()) return 0;
    for (const exo::NamedCounter& c : it->second.counters()) {
      if (name == c.name().c_str()) return c.value();
    }
    ADD_FAILURE() << service << " has no counter " << name;
    return 0;
  }
  std::uint64_t rejected(const std::string& service) {
    poll_status();
    auto it = status.find(service);
    return it == status.end() ? 0 : it->second.rejected_samples();
  }
  /// Samples the service's readers never saw: gaps in seq and losses reported by DDS.
  std::uint64_t lost(const std::string& service) {
    poll_status();
    auto it = status.find(service);
    return it == status.end() ? 0 : it->second.seq_gaps() + it->second.samples_lost();
  }
  std::optional<exo::ServiceState> state(const std::string& service) {
    poll_status();
    auto it = status.find(service);
    if (it == status.end()) return std::nullopt;
    return it->second.state();
  }
  // Waits for a status published after `after_ns` (the test's CLOCK_MONOTONIC).
  bool fresh_status(const std::string& service, std::int64_t after_ns,
                    std::chrono::milliseconds timeout) {
    const std::int64_t until = rt::now_ns() + timeout.count() * 1'000'000;
    for (;;) {
      poll_status();
      auto it = status.find(service);
      if (it != status.end() && it->second.stamp_ns() > after_ns) return true;
      if (rt::now_ns() >= until) return false;
      std::this_thread::sleep_for(10ms);
    }
  }
};

// Runs `tick(k)` once per millisecond for `duration` (k counts from 0 across calls).
class Clock1kHz {
 public:
  void run(std::chrono::milliseconds duration, const std::function<void(std::uint64_t)>& tick) {
    const std::int64_t end = rt::now_ns() + duration.count() * 1'000'000;
    if (next_ns_ == 0) next_ns_ = rt::now_ns();
    while (next_ns_ < end) {
      tick(k_++);
      next_ns_ += 1'000'000;
      const std::int64_t wait = next_ns_ - rt::now_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    }
  }
  std::uint64_t ticks() const { return k_; }

 private:
  std::int64_t next_ns_ = 0;
  std::uint64_t k_ = 0;
};

// Samples a service's readers lost: their seq gaps and DDS losses less the gaps the hostile
// seqs themselves make.
std::uint64_t really_lost(std::uint64_t gaps_and_losses, std::uint64_t made_by_the_test) {
  return gaps_and_losses > made_by_the_test ? gaps_and_losses - made_by_the_test : 0;
}

// A rejection count: every hostile sample sent counted, unless the service's reader lost samples
// (then at least one, and the losses make up the rest).
void expect_counted(const char* what, std::uint64_t counted, std::uint64_t sent,
                    std::uint64_t lost) {
  EXPECT_LE(counted, sent) << what;
  if (lost == 0) {
    EXPECT_EQ(counted, sent) << what;
  } else {
    EXPECT_GE(counted, 1u) << what << ": none counted (" << lost << " samples lost)";
    EXPECT_GE(counted + lost, sent) << what << " (" << lost << " samples lost)";
  }
}

template <typename A>
bool all_finite(const A& a) {
  return std::all_of(a.begin(), a.end(), [](double v) { return std::isfinite(v); });
}
template <typename A>
double max_abs(const A& a) {
  double m = 0.0;
  for (double v : a) m = std::max(m, std::isfinite(v) ? std::abs(v) : kInf);
  return m;
}

// A plausible SensorFrame of cycle `seq`: the legs swing slowly, heel contact alternates.
exo::SensorFrame good_frame(std::uint64_t seq) {
  exo::SensorFrame f;
  const double t = static_cast<double>(seq) * 1e-3;
  f.seq(seq);
  f.source_stamp_ns(rt::now_ns());
  for (std::size_t j = 0; j < kJoints; ++j) {
    f.q_rad()[j] = 0.3 + 0.2 * std::sin(kTwoPi * t + static_cast<double>(j));
    f.qd_rad_s()[j] = 0.2 * kTwoPi * std::cos(kTwoPi * t + static_cast<double>(j));
    f.torque_measured_nm()[j] = 1.0;
    f.cuff_force_n()[j] = 2.0;
    f.statusword()[j] = 0x0237;
  }
  const bool right_stance = std::fmod(t, 1.1) < 0.55;
  f.heel_contact()[0] = right_stance;
  f.toe_contact()[0] = right_stance;
  f.heel_contact()[1] = !right_stance;
  f.toe_contact()[1] = !right_stance;
  f.arrived_mask(0xFFFFFFFFu);
  return f;
}

// =============================================================================================
// SensorFrame -> exo_gait_phase

TEST(HostileInput, SensorFrameIntoGaitPhase) {
  Rig rig("gp");
  Process gp = rig.start(EXO_GAIT_PHASE_BIN, "gait_phase",
                         "gait_phase:\n  features: [prev_angle, cuff_force]\n");
  Node node(rig.domain);
  dds::Writer<exo::SensorFramePubSubType> frames(*node.participant, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime);
  dds::Reader<exo::GaitPhasePubSubType> phases(*node.participant, dds::topics::kGaitPhase,
                                               dds::TopicClass::kRealTime, nullptr);
  dds::Reader<exo::IntentEstimatePubSubType> intents(
      *node.participant, dds::topics::kIntentEstimate, dds::TopicClass::kRealTime, nullptr);

  std::uint64_t phase_count = 0, intent_count = 0, not_finite = 0, out_of_order = 0;
  std::uint64_t hostile_answered = 0;
  std::uint64_t last_phase_seq = 0, last_intent_seq = 0;
  double worst_phase = 0.0, worst_omega = 0.0, worst_intent = 0.0;
  std::vector<std::uint64_t> hostile_seqs;  // seqs that must get no answer
  auto drain = [&] {
    exo::GaitPhase p;
    while (phases.take(p)) {
      ++phase_count;
      if (!all_finite(p.phase_rad()) || !all_finite(p.amplitude()) ||
          !std::isfinite(p.omega_rad_s())) {
        ++not_finite;
      }
      worst_phase = std::max(worst_phase, max_abs(p.phase_rad()));
      worst_omega = std::max(worst_omega, std::abs(p.omega_rad_s()));
      if (p.seq() <= last_phase_seq) ++out_of_order;
      last_phase_seq = p.seq();
      if (std::find(hostile_seqs.begin(), hostile_seqs.end(), p.seq()) != hostile_seqs.end()) {
        ++hostile_answered;
      }
    }
    exo::IntentEstimate e;
    while (intents.take(e)) {
      ++intent_count;
      if (!all_finite(e.q_intent_rad()) || !all_finite(e.variance_rad2())) ++not_finite;
      worst_intent = std::max(worst_intent, max_abs(e.q_intent_rad()));
      if (e.seq() <= last_intent_seq) ++out_of_order;
      last_intent_seq = e.seq();
    }
  };

  // Good frames until exo_gait_phase answers.
  Clock1kHz clock;
  std::uint64_t seq = 1000;
  const std::int64_t up_until = rt::now_ns() + 10'000'000'000;
  while (phase_count < 50 && rt::now_ns() < up_until) {
    clock.run(50ms, [&](std::uint64_t) {
      (void)frames.write(good_frame(++seq));
      drain();
    });
  }
  ASSERT_GE(phase_count, 50u) << "exo_gait_phase never answered\n" << rig.log("gait_phase");
  ASSERT_TRUE(node.fresh_status("exo_gait_phase", 0, 3s));
  const std::uint64_t rejected0 = node.rejected("exo_gait_phase");
  const std::uint64_t lost0 = node.lost("exo_gait_phase");

  // Every 20 ms one hostile frame in the stream of good ones.
  struct Bad {
    const char* what;
    std::function<void(exo::SensorFrame&)> spoil;
    bool stale;  // a seq already answered (repeated or going back)
  };
  const std::vector<Bad> bad = {
      {"q NaN", [](exo::SensorFrame& f) { f.q_rad()[1] = kNan; }, false},
      {"qd +inf", [](exo::SensorFrame& f) { f.qd_rad_s()[2] = kInf; }, false},
      {"cuff force -inf", [](exo::SensorFrame& f) { f.cuff_force_n()[0] = -kInf; }, false},
      {"all NaN",
       [](exo::SensorFrame& f) {
         f.q_rad().fill(kNan);
         f.qd_rad_s().fill(kNan);
       },
       false},
      {"seq repeated", [](exo::SensorFrame& f) { f.q_rad().fill(5.0); }, true},
      {"seq back by 5",
       [](exo::SensorFrame& f) {
         f.seq(f.seq() - 5);
         f.q_rad().fill(5.0);
       },
       true},
  };
  std::size_t next_bad = 0;
  clock.run(std::chrono::milliseconds(20 * bad.size() + 20), [&](std::uint64_t k) {
    if (k % 20 == 0 && next_bad < bad.size()) {
      const Bad& b = bad[next_bad++];
      exo::SensorFrame f = good_frame(b.stale ? seq : seq + 1);
      if (!b.stale) ++seq;
      b.spoil(f);
      if (!b.stale) hostile_seqs.push_back(f.seq());
      (void)frames.write(f);
    } else {
      (void)frames.write(good_frame(++seq));
    }
    drain();
  });
  // And afterwards: good frames only, every one answered.
  const std::uint64_t phases_before_tail = phase_count;
  const std::int64_t tail_start = rt::now_ns();
  clock.run(500ms, [&](std::uint64_t) {
    (void)frames.write(good_frame(++seq));
    drain();
  });
  std::this_thread::sleep_for(50ms);
  drain();
  ASSERT_TRUE(node.fresh_status("exo_gait_phase", tail_start + 100'000'000, 3s));

  const std::uint64_t rejected_frames = node.counter("exo_gait_phase", "rejected_frames");
  const std::uint64_t stale_frames = node.counter("exo_gait_phase", "stale_frames");
  const std::uint64_t rejected = node.rejected("exo_gait_phase") - rejected0;
  // The frame 5 back makes the next good one look 5 ahead: not a loss.
  const std::uint64_t lost = really_lost(node.lost("exo_gait_phase") - lost0, 5);
  expect_counted("rejected_frames", rejected_frames, 4, lost);
  expect_counted("stale_frames", stale_frames, 2, lost);
  EXPECT_GE(rejected, rejected_frames + stale_frames);
  EXPECT_EQ(not_finite, 0u) << "a GaitPhase or IntentEstimate carried NaN or inf";
  EXPECT_EQ(out_of_order, 0u) << "an output repeated a seq or went back";
  EXPECT_EQ(hostile_answered, 0u) << "a rejected frame was answered";
  EXPECT_LE(worst_intent, 0.5 + 1e-9)
      << "the intent carried a hostile q (good q are in [0.1, 0.5])";
  EXPECT_GE(phase_count - phases_before_tail, 400u) << "fewer answers after the hostile frames";
  EXPECT_EQ(node.state("exo_gait_phase"), exo::STATE_ACTIVE);
  EXPECT_TRUE(gp.running());

  table().push_back({"SensorFrame -> exo_gait_phase", "q NaN, qd +inf, cuff -inf, all NaN",
                     "rejected_frames=" + std::to_string(rejected_frames),
                     "0 non-finite in " + std::to_string(phase_count + intent_count) +
                         " outputs; max |q_intent| " + num(worst_intent) + " rad"});
  table().push_back({"SensorFrame -> exo_gait_phase", "seq repeated, seq back by 5",
                     "stale_frames=" + std::to_string(stale_frames) + " (rejected_samples +" +
                         std::to_string(rejected) + ")",
                     std::to_string(out_of_order) + " outputs out of seq order, " +
                         std::to_string(hostile_answered) + " answers to rejected frames"});
}

// =============================================================================================
// SensorFrame and DesiredTrajectory -> exo_impedance (fed by the test, one trajectory per frame)

constexpr double kImpedanceLimitNm = 30.0;

exo::DesiredTrajectory good_trajectory(std::uint64_t seq, std::int64_t stamp_ns) {
  exo::DesiredTrajectory d;
  const double t = static_cast<double>(seq) * 1e-3;
  d.seq(seq);
  d.source_stamp_ns(stamp_ns);
  for (std::size_t j = 0; j < kJoints; ++j) {
    d.q_d_rad()[j] = 0.3 + 0.2 * std::sin(kTwoPi * t + static_cast<double>(j) + 0.1);
    d.qd_d_rad_s()[j] = 0.2 * kTwoPi * std::cos(kTwoPi * t + static_cast<double>(j) + 0.1);
    d.qdd_d_rad_s2()[j] = 0.0;
    d.kp_nm_per_rad()[j] = 60.0;
    d.kd_nm_s_per_rad()[j] = 2.0;
  }
  d.policy_id({1, 1});
  d.rollout_id({0, 0});
  return d;
}

struct ImpedanceRig {
  Rig rig;
  Process imp;
  Node node;
  dds::Writer<exo::SensorFramePubSubType> frames;
  dds::Writer<exo::DesiredTrajectoryPubSubType> trajectories;
  dds::Reader<exo::JointCommandPubSubType> commands;
  Clock1kHz clock;
  std::uint64_t seq = 5000;

  std::uint64_t count = 0, not_finite = 0, over_limit = 0, out_of_order = 0, last_seq = 0;
  double worst_torque = 0.0;

  explicit ImpedanceRig(const std::string& name)
      : rig(name),
        imp(rig.start(EXO_IMPEDANCE_BIN, "impedance",
                      "control:\n  torque_limit_nm: {hip: 30.0, knee: 30.0}\n")),
        node(rig.domain),
        frames(*node.participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime),
        trajectories(*node.participant, dds::topics::kDesiredTrajectory,
                     dds::TopicClass::kRealTime),
        commands(*node.participant, dds::topics::kJointCommand, dds::TopicClass::kRealTime,
                 nullptr) {}

  void drain() {
    exo::JointCommand c;
    while (commands.take(c)) {
      ++count;
      if (!all_finite(c.torque_nm())) ++not_finite;
      const double m = max_abs(c.torque_nm());
      worst_torque = std::max(worst_torque, m);
      if (m > kImpedanceLimitNm + 1e-9) ++over_limit;
      if (c.seq() <= last_seq) ++out_of_order;
      last_seq = c.seq();
    }
  }
  // One good cycle: the frame, then its trajectory.
  void good_cycle() {
    const exo::SensorFrame f = good_frame(++seq);
    (void)frames.write(f);
    (void)trajectories.write(good_trajectory(f.seq(), f.source_stamp_ns()));
    drain();
  }
  // Good cycles until commands flow (the controller ramps in from zero torque).
  void start() {
    const std::int64_t until = rt::now_ns() + 10'000'000'000;
    while (count < 300 && rt::now_ns() < until)
      clock.run(50ms, [&](std::uint64_t) { good_cycle(); });
    ASSERT_GE(count, 300u) << "exo_impedance never commanded\n" << rig.log("impedance");
    ASSERT_TRUE(node.fresh_status("exo_impedance", 0, 3s));
  }
  // Good cycles only, then a status from after them; returns the commands in that window.
  std::uint64_t tail() {
    const std::uint64_t before = count;
    const std::int64_t start_ns = rt::now_ns();
    clock.run(500ms, [&](std::uint64_t) { good_cycle(); });
    // Frames go on until a status from after them is here: without frames, exo_impedance
    // would rightly report its sensor timeout.
    const std::int64_t until = rt::now_ns() + 3'000'000'000;
    bool fresh = false;
    while (!fresh && rt::now_ns() < until) {
      clock.run(20ms, [&](std::uint64_t) { good_cycle(); });
      fresh = node.fresh_status("exo_impedance", start_ns + 100'000'000, 0ms);
    }
    EXPECT_TRUE(fresh);
    return count - before;
  }
};

TEST(HostileInput, SensorFrameIntoImpedance) {
  ImpedanceRig r("impf");
  r.start();
  if (HasFatalFailure()) return;
  const std::uint64_t rejected0 = r.node.rejected("exo_impedance");
  const std::uint64_t measurements0 = r.node.counter("exo_impedance", "rejected_measurements");
  const std::uint64_t after0 = r.node.counter("exo_impedance", "frames_after_command");

  // Every 20 ms a hostile frame instead of the good one (its trajectory still good), or, for
  // the seq cases, a second frame after the good cycle.
  struct Bad {
    const char* what;
    std::function<void(exo::SensorFrame&)> spoil;
    int back;  // -1: a new seq; 0: the seq just commanded (repeated); n: n below it
  };
  const std::vector<Bad> bad = {
      {"q NaN", [](exo::SensorFrame& f) { f.q_rad()[0] = kNan; }, -1},
      {"qd -inf", [](exo::SensorFrame& f) { f.qd_rad_s()[3] = -kInf; }, -1},
      {"q 1e6 rad", [](exo::SensorFrame& f) { f.q_rad().fill(1e6); }, -1},
      {"seq repeated", [](exo::SensorFrame& f) { f.q_rad().fill(1e6); }, 0},
      {"seq back by 3", [](exo::SensorFrame& f) { f.q_rad().fill(-1e6); }, 3},
  };
  std::size_t next_bad = 0;
  r.clock.run(std::chrono::milliseconds(20 * bad.size() + 20), [&](std::uint64_t k) {
    if (k % 20 == 10 && next_bad < bad.size()) {
      const Bad& b = bad[next_bad++];
      if (b.back < 0) {
        exo::SensorFrame f = good_frame(++r.seq);
        b.spoil(f);
        (void)r.frames.write(f);
        (void)r.trajectories.write(good_trajectory(f.seq(), f.source_stamp_ns()));
      } else {
        r.good_cycle();
        std::this_thread::sleep_for(700us);  // the good frame is commanded first
        exo::SensorFrame f = good_frame(r.seq - static_cast<std::uint64_t>(b.back));
        b.spoil(f);
        (void)r.frames.write(f);
      }
      r.drain();
    } else {
      r.good_cycle();
    }
  });
  const std::uint64_t tail = r.tail();

  const std::uint64_t measurements =
      r.node.counter("exo_impedance", "rejected_measurements") - measurements0;
  const std::uint64_t after = r.node.counter("exo_impedance", "frames_after_command") - after0;
  const std::uint64_t rejected = r.node.rejected("exo_impedance") - rejected0;
  EXPECT_GE(measurements, 2u);
  EXPECT_EQ(after, 2u);
  EXPECT_GE(rejected, 2u);
  EXPECT_EQ(r.not_finite, 0u) << "a JointCommand carried NaN or inf";
  EXPECT_EQ(r.over_limit, 0u) << "a JointCommand above the torque limit";
  EXPECT_EQ(r.out_of_order, 0u) << "a command repeated a seq or went back";
  EXPECT_GE(tail, 400u) << "fewer commands after the hostile frames";
  EXPECT_EQ(r.node.state("exo_impedance"), exo::STATE_ACTIVE);
  EXPECT_TRUE(r.imp.running());

  table().push_back({"SensorFrame -> exo_impedance", "q NaN, qd -inf",
                     "rejected_measurements=" + std::to_string(measurements) +
                         " (rejected_samples +" + std::to_string(rejected) + ")",
                     "0 non-finite in " + std::to_string(r.count) + " JointCommands"});
  table().push_back({"SensorFrame -> exo_impedance", "q 1e6 rad", "(finite: torque limited)",
                     "max |torque| " + num(r.worst_torque) + " N m (limit 30)"});
  table().push_back({"SensorFrame -> exo_impedance", "seq repeated, seq back by 3",
                     "frames_after_command=" + std::to_string(after),
                     std::to_string(r.out_of_order) + " commands out of seq order"});
}

TEST(HostileInput, DesiredTrajectoryIntoImpedance) {
  ImpedanceRig r("impt");
  r.start();
  if (HasFatalFailure()) return;
  const std::uint64_t rejected0 = r.node.rejected("exo_impedance");
  const std::uint64_t references0 = r.node.counter("exo_impedance", "rejected_references");
  const std::uint64_t clamped0 = r.node.counter("exo_impedance", "clamped_gains");
  const std::uint64_t after0 = r.node.counter("exo_impedance", "trajectories_after_command");

  struct Bad {
    const char* what;
    std::function<void(exo::DesiredTrajectory&)> spoil;
    bool after_command;  // sent for the seq just commanded, after its good trajectory
  };
  const std::vector<Bad> bad = {
      {"q_d NaN", [](exo::DesiredTrajectory& d) { d.q_d_rad()[1] = kNan; }, false},
      {"qdd_d +inf", [](exo::DesiredTrajectory& d) { d.qdd_d_rad_s2()[2] = kInf; }, false},
      {"K_P +inf", [](exo::DesiredTrajectory& d) { d.kp_nm_per_rad()[0] = kInf; }, false},
      {"K_D NaN", [](exo::DesiredTrajectory& d) { d.kd_nm_s_per_rad()[3] = kNan; }, false},
      {"K_P -50", [](exo::DesiredTrajectory& d) { d.kp_nm_per_rad().fill(-50.0); }, false},
      {"K_P 1e9", [](exo::DesiredTrajectory& d) { d.kp_nm_per_rad().fill(1e9); }, false},
      {"K_D 1e9", [](exo::DesiredTrajectory& d) { d.kd_nm_s_per_rad().fill(1e9); }, false},
      {"q_d 1e6 rad", [](exo::DesiredTrajectory& d) { d.q_d_rad().fill(1e6); }, false},
      {"seq repeated (K_P 1e9)", [](exo::DesiredTrajectory& d) { d.kp_nm_per_rad().fill(1e9); },
       true},
      {"seq back by 4 (q_d NaN)",
       [](exo::DesiredTrajectory& d) {
         d.seq(d.seq() - 4);
         d.q_d_rad().fill(kNan);
       },
       true},
  };
  std::size_t next_bad = 0;
  r.clock.run(std::chrono::milliseconds(20 * bad.size() + 20), [&](std::uint64_t k) {
    if (k % 20 == 10 && next_bad < bad.size()) {
      const Bad& b = bad[next_bad++];
      const exo::SensorFrame f = good_frame(++r.seq);
      (void)r.frames.write(f);
      exo::DesiredTrajectory d = good_trajectory(f.seq(), f.source_stamp_ns());
      if (b.after_command) {
        (void)r.trajectories.write(d);
        std::this_thread::sleep_for(700us);  // commanded with the good one first
      }
      b.spoil(d);
      (void)r.trajectories.write(d);
      r.drain();
    } else {
      r.good_cycle();
    }
  });
  const std::uint64_t tail = r.tail();

  const std::uint64_t references =
      r.node.counter("exo_impedance", "rejected_references") - references0;
  const std::uint64_t clamped = r.node.counter("exo_impedance", "clamped_gains") - clamped0;
  const std::uint64_t after =
      r.node.counter("exo_impedance", "trajectories_after_command") - after0;
  const std::uint64_t rejected = r.node.rejected("exo_impedance") - rejected0;
  EXPECT_GE(references, 5u);  // NaN, +inf, K_P +inf, K_D NaN, K_P -50 (each at least once)
  EXPECT_GE(clamped, 2u);     // K_P 1e9, K_D 1e9
  EXPECT_GE(after, 2u);
  EXPECT_GE(rejected, 6u);
  EXPECT_EQ(r.not_finite, 0u) << "a JointCommand carried NaN or inf";
  EXPECT_EQ(r.over_limit, 0u) << "a JointCommand above the torque limit";
  EXPECT_EQ(r.out_of_order, 0u);
  EXPECT_GE(tail, 400u) << "fewer commands after the hostile trajectories";
  EXPECT_EQ(r.node.state("exo_impedance"), exo::STATE_ACTIVE);
  EXPECT_TRUE(r.imp.running());

  table().push_back(
      {"DesiredTrajectory -> exo_impedance", "q_d NaN, qdd_d +inf, K_P +inf, K_D NaN, K_P -50",
       "rejected_references=" + std::to_string(references) + " (rejected_samples +" +
           std::to_string(rejected) + ")",
       "hold for that cycle; 0 non-finite in " + std::to_string(r.count) + " JointCommands"});
  table().push_back({"DesiredTrajectory -> exo_impedance", "K_P 1e9, K_D 1e9, q_d 1e6 rad",
                     "clamped_gains=" + std::to_string(clamped),
                     "max |torque| " + num(r.worst_torque) + " N m (limit 30)"});
  table().push_back({"DesiredTrajectory -> exo_impedance", "seq repeated, seq back by 4",
                     "trajectories_after_command=" + std::to_string(after),
                     std::to_string(r.out_of_order) + " commands out of seq order"});
}

// =============================================================================================
// GaitPhase (and its SensorFrame / IntentEstimate) -> exo_trajectory

constexpr double kKpMin = 10.0, kKpMax = 120.0;

TEST(HostileInput, GaitPhaseIntoTrajectory) {
  Rig rig("tr");
  Process tr = rig.start(EXO_TRAJECTORY_BIN, "trajectory",
                         "trajectory:\n  pilot: tester\n  policy_dir: " + rig.dir +
                             "/policies\nmotion:\n  gains: {kp_min_nm_per_rad: 10.0, "
                             "kp_max_nm_per_rad: 120.0, kp_initial_nm_per_rad: 50.0}\n");
  Node node(rig.domain);
  dds::Writer<exo::SensorFramePubSubType> frames(*node.participant, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime);
  dds::Writer<exo::IntentEstimatePubSubType> intents(
      *node.participant, dds::topics::kIntentEstimate, dds::TopicClass::kRealTime);
  dds::Writer<exo::GaitPhasePubSubType> phases(*node.participant, dds::topics::kGaitPhase,
                                               dds::TopicClass::kRealTime);
  dds::Reader<exo::DesiredTrajectoryPubSubType> desired(
      *node.participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime, nullptr);

  std::uint64_t count = 0, not_finite = 0, out_of_range = 0, out_of_order = 0, last_seq = 0;
  double worst_q = 0.0, kp_lo = kInf, kp_hi = 0.0;
  auto drain = [&] {
    exo::DesiredTrajectory d;
    while (desired.take(d)) {
      ++count;
      if (!all_finite(d.q_d_rad()) || !all_finite(d.qd_d_rad_s()) ||
          !all_finite(d.qdd_d_rad_s2()) || !all_finite(d.kp_nm_per_rad()) ||
          !all_finite(d.kd_nm_s_per_rad())) {
        ++not_finite;
      }
      worst_q = std::max(worst_q, max_abs(d.q_d_rad()));
      for (double kp : d.kp_nm_per_rad()) {
        kp_lo = std::min(kp_lo, kp);
        kp_hi = std::max(kp_hi, kp);
        if (!(kp >= kKpMin - 1e-9 && kp <= kKpMax + 1e-9)) ++out_of_range;
      }
      if (max_abs(d.q_d_rad()) > 3.0) ++out_of_range;  // beyond any joint's range
      if (d.seq() <= last_seq) ++out_of_order;
      last_seq = d.seq();
    }
  };
  std::uint64_t seq = 9000;
  auto make_phase = [](const exo::SensorFrame& f) {
    exo::GaitPhase p;
    const double t = static_cast<double>(f.seq()) * 1e-3;
    p.seq(f.seq());
    p.source_stamp_ns(f.source_stamp_ns());
    const double right = std::fmod(kTwoPi * t / 1.1, kTwoPi);
    for (std::size_t j = 0; j < kJoints; ++j) {
      p.phase_rad()[j] = j < 2 ? right : std::fmod(right + std::numbers::pi, kTwoPi);
      p.amplitude()[j] = 1.0;
    }
    p.omega_rad_s(kTwoPi / 1.1);
    p.step_count(static_cast<std::uint32_t>(t / 0.55));
    p.heel_strike_mask(0);
    p.state(exo::GAIT_WALKING);
    return p;
  };
  auto make_intent = [](const exo::SensorFrame& f) {
    exo::IntentEstimate e;
    e.seq(f.seq());
    e.source_stamp_ns(f.source_stamp_ns());
    e.q_intent_rad(f.q_rad());
    e.variance_rad2().fill(0.25);
    e.model_id(0);
    return e;
  };
  auto good_cycle = [&] {
    const exo::SensorFrame f = good_frame(++seq);
    (void)frames.write(f);
    (void)intents.write(make_intent(f));
    (void)phases.write(make_phase(f));
    drain();
  };

  Clock1kHz clock;
  const std::int64_t up_until = rt::now_ns() + 10'000'000'000;
  while (count < 100 && rt::now_ns() < up_until)
    clock.run(50ms, [&](std::uint64_t) { good_cycle(); });
  ASSERT_GE(count, 100u) << "exo_trajectory never answered\n" << rig.log("trajectory");
  ASSERT_TRUE(node.fresh_status("exo_trajectory", 0, 3s));
  const std::uint64_t rejected0 = node.rejected("exo_trajectory");
  const std::uint64_t lost0 = node.lost("exo_trajectory");

  enum class Kind { kPhase, kFrame, kIntent, kPhaseRepeat, kPhaseBack, kPhaseAhead };
  struct Bad {
    const char* what;
    Kind kind;
    std::function<void(exo::GaitPhase&)> spoil;
  };
  const std::vector<Bad> bad = {
      {"phase NaN", Kind::kPhase, [](exo::GaitPhase& p) { p.phase_rad()[0] = kNan; }},
      {"omega +inf", Kind::kPhase, [](exo::GaitPhase& p) { p.omega_rad_s(kInf); }},
      {"amplitude -inf", Kind::kPhase, [](exo::GaitPhase& p) { p.amplitude()[3] = -kInf; }},
      {"phase 1e9 rad", Kind::kPhase, [](exo::GaitPhase& p) { p.phase_rad().fill(1e9); }},
      {"omega -1e3 rad/s", Kind::kPhase, [](exo::GaitPhase& p) { p.omega_rad_s(-1e3); }},
      {"omega 1e6 rad/s", Kind::kPhase, [](exo::GaitPhase& p) { p.omega_rad_s(1e6); }},
      {"amplitude 1e6", Kind::kPhase, [](exo::GaitPhase& p) { p.amplitude().fill(1e6); }},
      {"state 200, mask 0xff", Kind::kPhase,
       [](exo::GaitPhase& p) {
         p.state(static_cast<exo::GaitState>(200));
         p.heel_strike_mask(0xff);
       }},
      {"SensorFrame q NaN", Kind::kFrame, nullptr},
      {"IntentEstimate +inf", Kind::kIntent, nullptr},
      {"seq repeated", Kind::kPhaseRepeat, [](exo::GaitPhase& p) { p.omega_rad_s(1e6); }},
      {"seq back by 6", Kind::kPhaseBack, [](exo::GaitPhase& p) { p.omega_rad_s(1e6); }},
      {"seq ahead by 1e6", Kind::kPhaseAhead, [](exo::GaitPhase&) {}},
  };
  std::size_t next_bad = 0;
  clock.run(std::chrono::milliseconds(20 * bad.size() + 20), [&](std::uint64_t k) {
    if (k % 20 != 10 || next_bad >= bad.size()) {
      good_cycle();
      return;
    }
    const Bad& b = bad[next_bad++];
    exo::SensorFrame f = good_frame(++seq);
    exo::IntentEstimate e = make_intent(f);
    exo::GaitPhase p = make_phase(f);
    switch (b.kind) {
      case Kind::kPhase:
        b.spoil(p);
        break;
      case Kind::kFrame:
        f.q_rad()[2] = kNan;
        break;
      case Kind::kIntent:
        e.q_intent_rad()[1] = kInf;
        break;
      case Kind::kPhaseRepeat:
      case Kind::kPhaseBack:
      case Kind::kPhaseAhead:
        break;
    }
    (void)frames.write(f);
    (void)intents.write(e);
    (void)phases.write(p);
    if (b.kind == Kind::kPhaseRepeat || b.kind == Kind::kPhaseBack || b.kind == Kind::kPhaseAhead) {
      exo::GaitPhase extra = make_phase(f);
      if (b.kind == Kind::kPhaseBack) extra.seq(f.seq() - 6);
      if (b.kind == Kind::kPhaseAhead) extra.seq(f.seq() + 1'000'000);
      b.spoil(extra);
      (void)phases.write(extra);
    }
    drain();
  });
  const std::uint64_t before_tail = count;
  const std::int64_t tail_start = rt::now_ns();
  clock.run(500ms, [&](std::uint64_t) { good_cycle(); });
  std::this_thread::sleep_for(30ms);
  drain();
  ASSERT_TRUE(node.fresh_status("exo_trajectory", tail_start + 100'000'000, 3s));

  const std::uint64_t invalid = node.counter("exo_trajectory", "invalid_inputs");
  const std::uint64_t stale = node.counter("exo_trajectory", "stale_samples");
  const std::uint64_t ahead = node.counter("exo_trajectory", "phases_ahead");
  const std::uint64_t frames_rejected = node.counter("exo_trajectory", "rejected_frames");
  const std::uint64_t intents_rejected = node.counter("exo_trajectory", "rejected_intents");
  const std::uint64_t rejected = node.rejected("exo_trajectory") - rejected0;
  // The GaitPhase 6 back makes the next good one look 6 ahead, the one 1e6 ahead a gap of
  // 1e6 - 1: not losses.
  const std::uint64_t lost = really_lost(node.lost("exo_trajectory") - lost0, 6 + 999'999);
  expect_counted("invalid_inputs", invalid, 3, lost);
  expect_counted("stale_samples", stale, 2, lost);
  expect_counted("phases_ahead", ahead, 1, lost);
  expect_counted("rejected_frames", frames_rejected, 1, lost);
  expect_counted("rejected_intents", intents_rejected, 1, lost);
  EXPECT_GE(rejected, invalid + stale + ahead + frames_rejected + intents_rejected);
  EXPECT_EQ(not_finite, 0u) << "a DesiredTrajectory carried NaN or inf";
  EXPECT_EQ(out_of_range, 0u) << "K_P outside [" << kKpMin << ", " << kKpMax
                              << "] or |q_d| > 3 rad: K_P in [" << kp_lo << ", " << kp_hi
                              << "], max |q_d| " << worst_q;
  EXPECT_EQ(out_of_order, 0u) << "a DesiredTrajectory repeated a seq or went back";
  EXPECT_GE(count - before_tail, 400u) << "fewer trajectories after the hostile samples";
  EXPECT_EQ(node.state("exo_trajectory"), exo::STATE_ACTIVE);
  EXPECT_TRUE(tr.running());

  table().push_back({"GaitPhase -> exo_trajectory", "phase NaN, omega +inf, amplitude -inf",
                     "invalid_inputs=" + std::to_string(invalid) + " (rejected_samples +" +
                         std::to_string(rejected) + ")",
                     "output held; 0 non-finite in " + std::to_string(count) + " outputs"});
  table().push_back(
      {"GaitPhase -> exo_trajectory",
       "phase 1e9, omega -1e3 / 1e6, amplitude 1e6, state 200, mask 0xff",
       "(finite: clamped by the RMP)",
       "K_P in [" + num(kp_lo) + ", " + num(kp_hi) + "], max |q_d| " + num(worst_q) + " rad"});
  table().push_back(
      {"GaitPhase -> exo_trajectory", "seq repeated, back by 6, ahead by 1e6",
       "stale_samples=" + std::to_string(stale) + ", phases_ahead=" + std::to_string(ahead),
       std::to_string(out_of_order) + " outputs out of seq order"});
  table().push_back({"SensorFrame / IntentEstimate -> exo_trajectory", "q NaN / q_intent +inf",
                     "rejected_frames=" + std::to_string(frames_rejected) +
                         ", rejected_intents=" + std::to_string(intents_rejected),
                     "newest good one used"});
}

// =============================================================================================
// JointCommand -> exo_can_io (behind exo_sim; the ground truth judges the drives' torque)

constexpr double kClampNm = 30.0;

TEST(HostileInput, JointCommandIntoCanIo) {
  Rig rig("io");
  Process sim = rig.start(EXO_SIM_BIN, "sim",
                          "sim:\n" + rig.buses + "  ground_truth_csv: " + rig.truth +
                              "\n  ground_truth_rate_hz: 2000\n");
  Process io = rig.start(EXO_CAN_IO_BIN, "can_io",
                         "can_io:\n" + rig.buses +
                             "  master: {startup_grace_ms: 1500}\n"
                             "  safety: {torque_limit_nm: [30.0, 30.0, 30.0, 30.0], "
                             "command_timeout_cycles: 10}\n");
  Node node(rig.domain);
  dds::Reader<exo::SensorFramePubSubType> frames(*node.participant, dds::topics::kSensorFrame,
                                                 dds::TopicClass::kRealTime, nullptr);
  dds::Writer<exo::JointCommandPubSubType> commands(*node.participant, dds::topics::kJointCommand,
                                                    dds::TopicClass::kRealTime);

  // The test is the controller: for every SensorFrame a command of its seq (a few N m). The
  // hostile command of the moment takes the place of the next one, or follows it.
  std::function<void(exo::JointCommand&)> hostile;
  bool hostile_follows = false;
  std::uint64_t frames_seen = 0;
  auto serve = [&](std::chrono::milliseconds duration) {
    const std::int64_t end = rt::now_ns() + duration.count() * 1'000'000;
    exo::SensorFrame f;
    while (rt::now_ns() < end) {
      bool any = false;
      while (frames.take(f)) {
        any = true;
        ++frames_seen;
        exo::JointCommand c;
        c.seq(f.seq());
        c.source_stamp_ns(f.source_stamp_ns());
        for (std::size_t j = 0; j < kJoints; ++j) {
          c.torque_nm()[j] =
              5.0 * std::sin(static_cast<double>(f.seq()) * 2e-3 + static_cast<double>(j));
        }
        c.mode(exo::MODE_IMPEDANCE);
        if (hostile && hostile_follows) (void)commands.write(c);
        if (hostile) {
          hostile(c);
          hostile = nullptr;
        }
        (void)commands.write(c);
      }
      if (!any) std::this_thread::sleep_for(100us);
    }
  };
  auto until_active = [&](std::chrono::milliseconds timeout) {
    const std::int64_t until = rt::now_ns() + timeout.count() * 1'000'000;
    while (rt::now_ns() < until) {
      serve(50ms);
      if (node.state("exo_can_io") == exo::STATE_ACTIVE) return true;
    }
    return false;
  };
  ASSERT_TRUE(until_active(20s)) << "exo_can_io never became active\n" << rig.log("can_io");
  // A status of exo_can_io published after the last `ago` of serving (commands go on meanwhile).
  auto fresh = [&](std::chrono::milliseconds ago) {
    const std::int64_t after = rt::now_ns() - ago.count() * 1'000'000;
    const std::int64_t until = rt::now_ns() + 3'000'000'000;
    while (rt::now_ns() < until) {
      serve(20ms);
      if (node.fresh_status("exo_can_io", after, 0ms)) return true;
    }
    return false;
  };
  ASSERT_TRUE(fresh(0ms));
  const std::uint64_t rejected0 = node.rejected("exo_can_io");
  const std::uint64_t safe0 = node.counter("exo_can_io", "safe_entries");

  auto send = [&](std::function<void(exo::JointCommand&)> spoil, bool follows) {
    hostile = std::move(spoil);
    hostile_follows = follows;
    serve(30ms);
  };
  // 1. Seq faults (each sent right after the good command of the cycle): refused, the good
  //    command stays. Before they were refused, the one far back tripped the watchdog
  //    (command_timeout_cycles 10 here, so that a late test process does not).
  send([](exo::JointCommand& c) { c.torque_nm().fill(1e3); }, true);  // repeated
  send(
      [](exo::JointCommand& c) {
        c.seq(c.seq() - 1);
        c.torque_nm().fill(25);
      },
      true);                                                                           // back 1
  send([](exo::JointCommand& c) { c.seq(c.seq() > 100 ? c.seq() - 100 : 0); }, true);  // back 100
  send([](exo::JointCommand& c) { c.seq(c.seq() + 20); }, true);                       // ahead 20
  send([](exo::JointCommand& c) { c.seq(c.seq() + 1'000'000); }, true);                // far ahead
  serve(300ms);
  ASSERT_TRUE(fresh(250ms));
  const std::uint64_t old_commands = node.counter("exo_can_io", "old_commands");
  const std::uint64_t future_commands = node.counter("exo_can_io", "future_commands");
  const std::uint64_t safe_after_seq = node.counter("exo_can_io", "safe_entries") - safe0;
  EXPECT_EQ(old_commands, 3u);
  EXPECT_EQ(future_commands, 2u);
  EXPECT_EQ(safe_after_seq, 0u) << "a command with a bad seq put exo_can_io into its safe state";
  EXPECT_EQ(node.state("exo_can_io"), exo::STATE_ACTIVE);

  // 2. Out-of-range torque: clamped.
  const std::uint64_t clamped0 = node.counter("exo_can_io", "torque_clamped");
  for (int i = 0; i < 5; ++i) {
    send([](exo::JointCommand& c) { c.torque_nm() = {1e6, -1e6, 1e300, -1e300}; }, false);
  }
  serve(300ms);
  ASSERT_TRUE(fresh(250ms));
  const std::uint64_t clamped = node.counter("exo_can_io", "torque_clamped") - clamped0;
  EXPECT_GE(clamped, 4u);

  // 3. NaN and infinite torque: the safe state at once, then re-armed by good commands.
  const std::uint64_t invalid0 = node.counter("exo_can_io", "invalid_commands");
  const std::uint64_t refused0 =
      node.counter("exo_can_io", "old_commands") + node.counter("exo_can_io", "future_commands");
  send([](exo::JointCommand& c) { c.torque_nm()[1] = kNan; }, false);
  serve(200ms);
  send([](exo::JointCommand& c) { c.torque_nm()[2] = kInf; }, false);
  serve(200ms);
  send([](exo::JointCommand& c) { c.torque_nm()[0] = -kInf; }, false);
  // Running normally afterwards: active again, and commands in use.
  const bool active = until_active(3s);
  ASSERT_TRUE(fresh(0ms));
  const std::uint64_t newest_before = node.counter("exo_can_io", "newest_command_seq");
  serve(300ms);
  ASSERT_TRUE(fresh(250ms));
  const std::uint64_t newest_after = node.counter("exo_can_io", "newest_command_seq");
  const std::uint64_t rejected = node.rejected("exo_can_io") - rejected0;
  const std::uint64_t invalid_total = node.counter("exo_can_io", "invalid_commands") - invalid0;
  // Each non-finite command refused: as invalid, or (a CI run: 2 of 3 invalid, 8 rejected in
  // all) as old or future when the loaded machine delayed it past the frame it names.
  const std::uint64_t refused = node.counter("exo_can_io", "old_commands") +
                                node.counter("exo_can_io", "future_commands") - refused0;
  EXPECT_GE(invalid_total, 1u);
  EXPECT_GE(invalid_total + refused, 3u);
  EXPECT_GE(rejected, 8u);  // 5 seq faults + 3 non-finite
  EXPECT_TRUE(active) << "exo_can_io did not re-arm after the non-finite commands";
  EXPECT_GT(newest_after, newest_before + 100);
  EXPECT_TRUE(io.running());

  // The drives: every torque applied finite and within the clamp.
  sim.kill(SIGTERM);
  (void)sim.wait(5s);
  const test::GroundTruthCsv gt(rig.truth);
  ASSERT_GT(gt.rows(), 1000u) << "no ground truth";
  double worst = 0.0;
  std::uint64_t not_finite = 0;
  for (std::string_view joint : kJointNames) {
    const std::vector<double>& tau = gt.column("tau_applied_" + std::string(joint) + "_nm");
    ASSERT_FALSE(tau.empty()) << "no tau_applied column for " << joint;
    for (double t : tau) {
      if (!std::isfinite(t)) ++not_finite;
      worst = std::max(worst, std::abs(t));
    }
  }
  EXPECT_EQ(not_finite, 0u);
  EXPECT_LE(worst, kClampNm + 1e-9) << "the drives got more than the clamp";

  table().push_back({"JointCommand -> exo_can_io", "seq repeated, back by 1 and by 100",
                     "old_commands=" + std::to_string(old_commands),
                     "refused, good command kept; safe entries " + std::to_string(safe_after_seq)});
  table().push_back({"JointCommand -> exo_can_io", "seq ahead by 20 and by 1e6",
                     "future_commands=" + std::to_string(future_commands),
                     "refused, good command kept"});
  table().push_back({"JointCommand -> exo_can_io", "torque +-1e6, +-1e300 N m",
                     "torque_clamped +" + std::to_string(clamped),
                     "max |tau applied| " + num(worst) + " N m (clamp 30, ground truth)"});
  table().push_back({"JointCommand -> exo_can_io", "torque NaN, +inf, -inf",
                     "invalid_commands +" + std::to_string(invalid_total) + " (rejected_samples +" +
                         std::to_string(rejected) + ")",
                     "safe state, re-armed; " + std::to_string(not_finite) + " non-finite of " +
                         std::to_string(gt.rows()) + " ground-truth rows"});
}

// =============================================================================================
// CycleRecord -> exo_learner

constexpr int kRecordPoints = 40;

TEST(HostileInput, CycleRecordIntoLearner) {
  Rig rig("ln");
  Process ln = rig.start(EXO_LEARNER_BIN, "learner", R"(motion:
  shape_basis: {count: 6}
  gain_basis: {count: 4}
  gains: {kp_min_nm_per_rad: 10.0, kp_max_nm_per_rad: 120.0, kp_initial_nm_per_rad: 50.0}
  recorder: {points: 40}
learner:
  learning:
    seed: 5
    cycles_per_sequence: 2
    exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0, goal_rad: 0.03}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 4}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 3}
  intent: {enabled: false}
)");
  Node node(rig.domain);
  dds::Reader<exo::PolicyPubSubType> policies(*node.participant, dds::topics::kPolicy,
                                              dds::TopicClass::kState, nullptr);
  dds::Writer<exo::CycleRecordPubSubType> records(*node.participant, dds::topics::kCycleRecord,
                                                  dds::TopicClass::kRecord);
  std::optional<exo::Policy> policy;
  std::uint64_t policies_seen = 0, not_finite = 0;
  auto drain = [&] {
    exo::Policy p;
    while (policies.take(p)) {
      ++policies_seen;
      for (const exo::JointPolicy& jp : p.joints()) {
        if (!all_finite(jp.shape_weights()) || !all_finite(jp.gain_weights()) ||
            !all_finite(jp.shape_noise()) || !all_finite(jp.gain_noise()) ||
            !std::isfinite(jp.goal_rad()) || !std::isfinite(jp.goal_noise_rad())) {
          ++not_finite;
        }
      }
      policy = p;
    }
  };
  auto wait_policy = [&](std::chrono::milliseconds timeout) {
    const std::int64_t until = rt::now_ns() + timeout.count() * 1'000'000;
    while (rt::now_ns() < until) {
      drain();
      if (policy) return true;
      std::this_thread::sleep_for(10ms);
    }
    return false;
  };
  ASSERT_TRUE(wait_policy(15s)) << "exo_learner published no Policy\n" << rig.log("learner");
  ASSERT_TRUE(node.fresh_status("exo_learner", 0, 3s));

  std::uint64_t cycle_index = 0;
  auto good_record = [&](std::uint8_t leg) {
    exo::CycleRecord r;
    r.policy_id(policy->policy_id());
    r.rollout_id(policy->rollout_id());
    r.cycle_index(++cycle_index);
    r.leg(leg);
    r.start_stamp_ns(rt::now_ns());
    r.duration_ns(1'100'000'000);
    r.first_seq(cycle_index * 1100);
    r.last_seq(cycle_index * 1100 + 1099);
    r.missing_samples(0);
    r.points().resize(kRecordPoints);
    for (int i = 0; i < kRecordPoints; ++i) {
      exo::CyclePoint& p = r.points()[static_cast<std::size_t>(i)];
      p.phase_rad(kTwoPi * i / (kRecordPoints - 1));
      for (std::size_t j = 0; j < kJoints; ++j) {
        p.q_rad()[j] = 0.3 + 0.2 * std::sin(p.phase_rad());
        p.q_d_rad()[j] = 0.3 + 0.2 * std::sin(p.phase_rad());
        p.q_intent_rad()[j] = 0.32 + 0.2 * std::sin(p.phase_rad());
        p.cuff_force_n()[j] = 2.0;
        p.kp_nm_per_rad()[j] = 50.0;
        p.qdd_d_rad_s2()[j] = -0.2 * 32.6 * std::sin(p.phase_rad());
      }
    }
    return r;
  };
  auto settle = [&] {
    std::this_thread::sleep_for(150ms);
    drain();
  };
  const std::uint64_t bad0 = node.counter("exo_learner", "discarded_bad_cycle");
  const std::uint64_t rejected0 = node.rejected("exo_learner");

  struct Bad {
    const char* what;
    std::function<void(exo::CycleRecord&)> spoil;
  };
  const std::vector<Bad> bad = {
      {"kp NaN", [](exo::CycleRecord& r) { r.points()[3].kp_nm_per_rad()[0] = kNan; }},
      {"cuff force +inf", [](exo::CycleRecord& r) { r.points()[7].cuff_force_n()[1] = kInf; }},
      {"q NaN (not at a via point)", [](exo::CycleRecord& r) { r.points()[11].q_rad()[0] = kNan; }},
      {"phase NaN", [](exo::CycleRecord& r) { r.points()[0].phase_rad(kNan); }},
      {"q_intent -inf", [](exo::CycleRecord& r) { r.points()[20].q_intent_rad()[1] = -kInf; }},
      {"0 points", [](exo::CycleRecord& r) { r.points().clear(); }},
      {"1 point", [](exo::CycleRecord& r) { r.points().resize(1); }},
      {"39 points", [](exo::CycleRecord& r) { r.points().resize(39); }},
      {"200 points",
       [](exo::CycleRecord& r) {
         const exo::CyclePoint p = r.points()[0];
         r.points().resize(200, p);
       }},
      {"leg 7", [](exo::CycleRecord& r) { r.leg(7); }},
  };
  for (const Bad& b : bad) {
    exo::CycleRecord r = good_record(0);
    b.spoil(r);
    (void)records.write(r);
  }
  settle();
  ASSERT_TRUE(node.fresh_status("exo_learner", rt::now_ns(), 3s));
  const std::uint64_t bad_cycles = node.counter("exo_learner", "discarded_bad_cycle") - bad0;
  EXPECT_EQ(bad_cycles, bad.size());

  // The rollout the hostile records named is still out: its good cycle is taken, a replay of it
  // is stale. Then good records for both legs; the learner keeps learning.
  const std::uint64_t rollouts0 = node.counter("exo_learner", "rollouts");
  const std::uint64_t stale0 = node.counter("exo_learner", "discarded_stale");
  const exo::CycleRecord first = good_record(0);
  (void)records.write(first);
  settle();
  (void)records.write(first);  // the same record again
  settle();
  for (int i = 0; i < 12; ++i) {
    (void)records.write(good_record(static_cast<std::uint8_t>(i % 2)));
    settle();
  }
  ASSERT_TRUE(node.fresh_status("exo_learner", rt::now_ns(), 3s));
  const std::uint64_t rollouts = node.counter("exo_learner", "rollouts") - rollouts0;
  const std::uint64_t rejected = node.rejected("exo_learner") - rejected0;
  EXPECT_GE(rollouts, 4u) << "the learner stopped taking good records";
  EXPECT_GE(node.counter("exo_learner", "discarded_stale") - stale0, 1u)
      << "the replayed record was not refused as stale";
  EXPECT_EQ(not_finite, 0u) << "a Policy carried NaN or inf";
  EXPECT_EQ(node.state("exo_learner"), exo::STATE_ACTIVE);
  EXPECT_TRUE(ln.running());

  table().push_back(
      {"CycleRecord -> exo_learner", "kp NaN, force +inf, q NaN, phase NaN, q_intent -inf",
       "discarded_bad_cycle (in the " + std::to_string(bad_cycles) + " below)",
       "never costed; 0 non-finite in " + std::to_string(policies_seen) + " Policies"});
  table().push_back({"CycleRecord -> exo_learner", "0, 1, 39, 200 points (40 expected), leg 7",
                     "discarded_bad_cycle=" + std::to_string(bad_cycles) + " (rejected_samples +" +
                         std::to_string(rejected) + ")",
                     "rollout kept, its good cycle taken"});
  table().push_back({"CycleRecord -> exo_learner", "the same record twice",
                     "discarded_stale +" +
                         std::to_string(node.counter("exo_learner", "discarded_stale") - stale0),
                     std::to_string(rollouts) + " good rollouts taken after"});
}

}  // namespace
}  // namespace exo
