// exo_trajectory as a real process in the chain exo_sim -> exo_can_io -> exo_gait_phase ->
// exo_trajectory over shared-memory DDS:
//  * one DesiredTrajectory per GaitPhase (same seq and stamp), q_d follows the pilot's gait
//    (default policy: imitation of the flat-walking profile the simulated pilot walks);
//  * a CycleRecord per leg cycle whose ids are the ones DesiredTrajectory carried for that leg;
//  * policies from a test-side "learner": invalid ones (NaN, wrong size, gain out of bounds) are
//    rejected and the running one stays; a valid exploring one is applied per leg exactly at
//    that leg's heel strike, runs one cycle, and the leg then returns to its mean; the mean is
//    persisted to the pilot's policy file;
//  * start-up: a damaged policy file is refused (error line) and the default runs; a good one is
//    loaded.

#include <unistd.h>

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "dds/endpoints.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "motion/motion_config.hpp"
#include "motion/policy.hpp"
#include "motion/policy_file.hpp"
#include "process.hpp"
#include "rt/clock.hpp"
#include "samples.hpp"

namespace exo {
namespace {

using test::Process;
using test::read_file;
using namespace std::chrono_literals;

struct Rig {
  int domain = test::unique_domain_id();
  std::string dir, policy_dir;
  std::string sim_cfg, io_cfg, gp_cfg, tr_cfg;

  explicit Rig(const std::string& name) {
    dir = "/tmp/exo_trajectory_test_" + std::to_string(getpid()) + "_" + name;
    policy_dir = dir + "/policies";
    std::system(("mkdir -p " + policy_dir).c_str());
    const std::string tag = "t" + std::to_string(getpid()) + name;
    const std::string buses = "  buses:\n    actuators: {backend: virtual, virtual: {name: " + tag +
                              "_act}}\n    sensors: {backend: virtual, virtual: {name: " + tag +
                              "_sen}}\n";
    const std::string dds = "dds: {domain_id: " + std::to_string(domain) + "}\n";
    sim_cfg = dir + "/sim.yaml";
    std::ofstream(sim_cfg) << dds << "sim:\n"
                           << buses << "  profile: " << EXO_SOURCE_DIR
                           << "/deploy/profiles/flat_walking.yaml\n";
    io_cfg = dir + "/can_io.yaml";
    std::ofstream(io_cfg) << dds << "can_io:\n" << buses << "  master: {startup_grace_ms: 1500}\n";
    gp_cfg = dir + "/gait_phase.yaml";
    std::ofstream(gp_cfg) << dds;
    tr_cfg = dir + "/trajectory.yaml";
    // The deployed motion section, with this test's domain, policy directory and a short status
    // period (the policy is persisted from the status thread).
    std::ofstream(tr_cfg) << dds << "status: {period_s: 0.2}\n"
                          << "trajectory:\n  pilot: tester\n  policy_dir: " << policy_dir
                          << "\n  default_policy: {profile: " << EXO_SOURCE_DIR
                          << "/deploy/profiles/flat_walking.yaml}\n"
                          << motion_section();
  }
  ~Rig() { std::system(("rm -rf " + dir).c_str()); }

  static std::string motion_section() {
    const std::string deployed =
        read_file(std::string(EXO_SOURCE_DIR) + "/deploy/config/trajectory.yaml");
    const std::size_t at = deployed.find("\nmotion:");
    return at == std::string::npos ? std::string() : deployed.substr(at + 1);
  }
  std::string policy_file() const { return policy_dir + "/tester.policy"; }

  Process sim() const {
    return Process({EXO_SIM_BIN, "--config", sim_cfg, "--log-level", "warn"}, dir + "/sim.log");
  }
  Process can_io() const {
    return Process({EXO_CAN_IO_BIN, "--config", io_cfg, "--log-level", "warn"},
                   dir + "/can_io.log");
  }
  Process gait_phase() const {
    return Process({EXO_GAIT_PHASE_BIN, "--config", gp_cfg, "--log-level", "warn"},
                   dir + "/gait_phase.log");
  }
  Process trajectory() const {
    return Process({EXO_TRAJECTORY_BIN, "--config", tr_cfg, "--log-level", "info"},
                   dir + "/trajectory.log");
  }
  std::string trajectory_log() const { return read_file(dir + "/trajectory.log"); }
};

// The test's own view of the DDS domain.
struct Observer {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::RtReader<exo::SensorFramePubSubType>> frames;
  std::unique_ptr<dds::RtReader<exo::GaitPhasePubSubType>> phases;
  std::unique_ptr<dds::RtReader<exo::DesiredTrajectoryPubSubType>> desired;
  std::unique_ptr<dds::Reader<exo::CycleRecordPubSubType>> records;
  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status;
  std::unique_ptr<dds::Writer<exo::PolicyPubSubType>> policy;
  dds::Wakeup wake;

  explicit Observer(int domain) {
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = "observer";
    participant = std::make_unique<dds::Participant>(c);
    frames = std::make_unique<dds::RtReader<exo::SensorFramePubSubType>>(
        *participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, &wake);
    phases = std::make_unique<dds::RtReader<exo::GaitPhasePubSubType>>(
        *participant, dds::topics::kGaitPhase, dds::TopicClass::kRealTime, &wake);
    desired = std::make_unique<dds::RtReader<exo::DesiredTrajectoryPubSubType>>(
        *participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime, &wake);
    records = std::make_unique<dds::Reader<exo::CycleRecordPubSubType>>(
        *participant, dds::topics::kCycleRecord, dds::TopicClass::kRecord, &wake);
    status = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, &wake);
    policy = std::make_unique<dds::Writer<exo::PolicyPubSubType>>(
        *participant, dds::topics::kPolicy, dds::TopicClass::kState);
  }
};

struct DesiredSeen {
  std::int64_t stamp = 0;
  std::array<double, 4> q_d{}, kp{}, kd{};
  std::array<std::uint32_t, 2> policy{}, rollout{};
};
struct FrameSeen {
  std::int64_t stamp = 0;
  std::array<double, 4> q{};
};
struct PhaseSeen {
  std::int64_t stamp = 0;
  std::uint8_t heel_strikes = 0;
  bool walking = false;
};

// Everything the observer saw, matched by seq at the end (the topics arrive on different
// threads, so an answer may be taken before its input).
struct Recording {
  std::map<std::uint64_t, FrameSeen> frames;
  std::map<std::uint64_t, PhaseSeen> phases;
  std::map<std::uint64_t, DesiredSeen> desired;
  std::vector<exo::CycleRecord> records;
  std::optional<exo::ServiceStatus> last_trajectory_status;
};

class Collector {
 public:
  explicit Collector(Observer& obs) : obs_(obs) {}

  void drain(Recording& rec, bool take_frames = true) {
    while (obs_.frames->take(f_)) {
      if (take_frames) rec.frames[f_.seq()] = FrameSeen{f_.source_stamp_ns(), f_.q_rad()};
    }
    while (obs_.phases->take(p_)) {
      rec.phases[p_.seq()] =
          PhaseSeen{p_.source_stamp_ns(), p_.heel_strike_mask(), p_.state() == exo::GAIT_WALKING};
    }
    while (obs_.desired->take(d_)) {
      DesiredSeen s;
      s.stamp = d_.source_stamp_ns();
      s.q_d = d_.q_d_rad();
      s.kp = d_.kp_nm_per_rad();
      s.kd = d_.kd_nm_s_per_rad();
      s.policy = d_.policy_id();
      s.rollout = d_.rollout_id();
      rec.desired[d_.seq()] = s;
    }
    while (obs_.records->take(r_)) rec.records.push_back(r_);
    while (obs_.status->take(st_)) {
      if (std::string(st_.service().c_str()) == "exo_trajectory") {
        rec.last_trajectory_status = st_;
      }
    }
  }
  // Waits on the observer's wakeup for `duration`, draining everything.
  void run_for(Recording& rec, std::chrono::nanoseconds duration, bool take_frames = true) {
    const std::int64_t until = rt::now_ns() + duration.count();
    while (rt::now_ns() < until) {
      (void)dds::Wakeup::wait_any({obs_.wake.fd()}, 10'000'000);
      obs_.wake.drain();
      drain(rec, take_frames);
    }
  }
  // Until the chain delivers DesiredTrajectory at all (the CAN master has a start-up grace).
  bool wait_for_desired(Recording& rec, std::chrono::seconds timeout) {
    const std::int64_t until = rt::now_ns() + std::chrono::nanoseconds(timeout).count();
    while (rec.desired.empty() && rt::now_ns() < until) {
      (void)dds::Wakeup::wait_any({obs_.wake.fd()}, 10'000'000);
      obs_.wake.drain();
      drain(rec, false);
    }
    return !rec.desired.empty();
  }

 private:
  Observer& obs_;
  exo::SensorFrame f_;
  exo::GaitPhase p_;
  exo::DesiredTrajectory d_;
  exo::CycleRecord r_;
  exo::ServiceStatus st_;
};

std::optional<std::uint64_t> counter_of(const exo::ServiceStatus& s, const std::string& name) {
  for (const exo::NamedCounter& c : s.counters()) {
    if (name == c.name().c_str()) return c.value();
  }
  return std::nullopt;
}

motion::MotionConfig deployed_motion_config() {
  const std::string text = Rig::motion_section();
  const config::Document doc = config::Document::from_string(text, "<deployed motion>");
  return motion::MotionConfig::from_config(doc.root().child("motion"));
}

// A policy the validator accepts: flat shape at the given goals, constant gain.
exo::Policy sample_policy(const motion::MotionConfig& config, std::uint32_t policy_id,
                          std::uint32_t rollout_id, bool exploring, double kp) {
  JointVector goals;
  goals << 0.15, 0.35, 0.15, 0.35;
  motion::Policy p = motion::flat_policy(config, goals);
  p.policy_id = policy_id;
  p.rollout_id = rollout_id;
  p.update_count = 3;
  p.exploring = exploring;
  for (motion::JointPolicy& j : p.joints) {
    j.gain_weights.setConstant(kp);
    if (exploring) {
      // The rollout's noise: the mean (weights - noise) is the same policy at kp - 5.
      j.shape_noise = motion::BasisVector::Zero(j.shape_weights.size());
      j.gain_noise = motion::BasisVector::Constant(j.gain_weights.size(), 5.0);
    }
  }
  exo::Policy s;
  trajectory::to_policy_sample(p, s);
  return s;
}

TEST(TrajectoryProcesses, DesiredTrajectoryForEveryGaitPhaseFollowsTheGaitWithCycleRecords) {
  Rig rig("chain");
  Process sim = rig.sim();
  Process io = rig.can_io();
  Process gp = rig.gait_phase();
  Process tr = rig.trajectory();
  Observer obs(rig.domain);
  Collector col(obs);
  Recording rec;

  ASSERT_TRUE(col.wait_for_desired(rec, 25s)) << "no DesiredTrajectory; log:\n"
                                              << rig.trajectory_log();
  // Walking is confirmed after two heel strikes; give the phase three strides to lock.
  col.run_for(rec, 4s, false);
  rec = Recording{};
  col.run_for(rec, 7s);
  col.run_for(rec, 300ms, false);  // answers in flight

  // One DesiredTrajectory per GaitPhase, with the seq and stamp of its SensorFrame.
  std::uint64_t missing = 0, stamp_mismatch = 0, compared = 0;
  double sq_err = 0.0, sum_q = 0.0, sum_qd = 0.0, sum_qq = 0.0, sum_dd = 0.0, sum_qdq = 0.0;
  for (const auto& [seq, frame] : rec.frames) {
    const auto phase = rec.phases.find(seq);
    if (phase == rec.phases.end()) continue;  // not this test's concern (gait_phase's tests)
    const auto d = rec.desired.find(seq);
    if (d == rec.desired.end()) {
      ++missing;
      continue;
    }
    if (d->second.stamp != frame.stamp || phase->second.stamp != frame.stamp) ++stamp_mismatch;
    for (std::size_t j = 0; j < 4; ++j) {
      const double e = d->second.q_d[j] - frame.q[j];
      sq_err += e * e;
      EXPECT_GE(d->second.kp[j], 10.0 - 1e-9);
      EXPECT_LE(d->second.kp[j], 300.0 + 1e-9);
      EXPECT_NEAR(d->second.kd[j], std::sqrt(d->second.kp[j]), 1e-9);  // xi = 1
    }
    // Correlation of q_d with q on the right knee (the largest swing).
    sum_q += frame.q[1];
    sum_qd += d->second.q_d[1];
    sum_qq += frame.q[1] * frame.q[1];
    sum_dd += d->second.q_d[1] * d->second.q_d[1];
    sum_qdq += frame.q[1] * d->second.q_d[1];
    ++compared;
  }
  ASSERT_GT(compared, 5000u) << "too few matched samples in 7 s at 1 kHz";
  EXPECT_LE(missing, compared / 500) << "GaitPhase samples without a DesiredTrajectory";
  EXPECT_EQ(stamp_mismatch, 0u);
  const double n = static_cast<double>(compared);
  const double rms = std::sqrt(sq_err / (4.0 * n));
  const double cov = sum_qdq / n - (sum_q / n) * (sum_qd / n);
  const double var_q = sum_qq / n - (sum_q / n) * (sum_q / n);
  const double var_d = sum_dd / n - (sum_qd / n) * (sum_qd / n);
  const double correlation = cov / std::sqrt(var_q * var_d);
  std::printf("q_d - q RMS over 4 joints: %.4f rad; right-knee correlation %.3f (%llu samples)\n",
              rms, correlation, static_cast<unsigned long long>(compared));
  // The pilot walks the profile the default policy imitates; without a controller the drives
  // are in their safe state, so q is the pilot's own gait.
  EXPECT_LT(rms, 0.12) << "q_d does not follow the gait";
  EXPECT_GT(correlation, 0.9);

  // CycleRecords: about one per leg and stride, ids as DesiredTrajectory said for that leg.
  std::array<int, 2> per_leg{};
  for (const exo::CycleRecord& r : rec.records) {
    ASSERT_LT(r.leg(), 2);
    ++per_leg[r.leg()];
    EXPECT_EQ(r.points().size(), 100u);
    EXPECT_GT(r.duration_ns(), 800'000'000);
    EXPECT_LT(r.duration_ns(), 1'500'000'000);
    const auto d = rec.desired.find(r.first_seq());
    if (d != rec.desired.end()) {
      EXPECT_EQ(d->second.policy[r.leg()], r.policy_id());
      EXPECT_EQ(d->second.rollout[r.leg()], r.rollout_id());
    }
    // The record's samples follow its leg's heel strike.
    const auto hs = rec.phases.find(r.first_seq());
    if (hs != rec.phases.end()) {
      EXPECT_NE(hs->second.heel_strikes & (1u << r.leg()), 0) << "cycle does not start at a HS";
    }
  }
  EXPECT_GE(per_leg[0], 4);
  EXPECT_GE(per_leg[1], 4);
  ASSERT_TRUE(rec.last_trajectory_status.has_value());
  EXPECT_EQ(rec.last_trajectory_status->state(), exo::STATE_ACTIVE);
  EXPECT_NE(rig.trajectory_log().find("start_policy=\"imitation of"), std::string::npos);

  tr.kill(SIGINT);
  EXPECT_EQ(tr.wait(5s), 0);
}

TEST(TrajectoryProcesses, RejectsInvalidPoliciesAndAppliesAValidOneAtEachLegsHeelStrike) {
  Rig rig("policy");
  Process sim = rig.sim();
  Process io = rig.can_io();
  Process gp = rig.gait_phase();
  Process tr = rig.trajectory();
  Observer obs(rig.domain);
  Collector col(obs);
  Recording rec;
  const motion::MotionConfig motion_config = deployed_motion_config();

  ASSERT_TRUE(col.wait_for_desired(rec, 25s)) << rig.trajectory_log();
  col.run_for(rec, 3s, false);

  // Three invalid policies: NaN, wrong size, gain above K_max.
  exo::Policy nan = sample_policy(motion_config, 5, 0, false, 60.0);
  nan.joints()[1].shape_weights()[3] = std::nan("");
  exo::Policy short_one = sample_policy(motion_config, 6, 0, false, 60.0);
  short_one.joints()[2].gain_weights().pop_back();
  exo::Policy too_stiff = sample_policy(motion_config, 7, 0, false, 60.0);
  too_stiff.joints()[0].gain_weights()[4] = 301.0;
  // Policy is a state topic (keep last 1: a newer policy replaces one not yet taken), so the
  // three are sent apart.
  rec = Recording{};
  ASSERT_TRUE(obs.policy->write(nan));
  col.run_for(rec, 300ms, false);
  ASSERT_TRUE(obs.policy->write(short_one));
  col.run_for(rec, 300ms, false);
  ASSERT_TRUE(obs.policy->write(too_stiff));
  col.run_for(rec, 1500ms, false);
  for (const auto& [seq, d] : rec.desired) {
    EXPECT_EQ(d.policy[0], 0u) << "an invalid policy ran at seq " << seq;
    EXPECT_EQ(d.policy[1], 0u);
  }
  ASSERT_TRUE(rec.last_trajectory_status.has_value());
  EXPECT_EQ(counter_of(*rec.last_trajectory_status, "policies_rejected"), 3u);
  const std::string log = rig.trajectory_log();
  EXPECT_NE(log.find("event=policy_rejected policy_id=5"), std::string::npos) << log;
  EXPECT_NE(log.find("right_knee [3]: non-finite value"), std::string::npos) << log;

  // A valid exploring rollout (policy 8, rollout 2, K_P 80 around a mean of 75).
  rec = Recording{};
  ASSERT_TRUE(obs.policy->write(sample_policy(motion_config, 8, 2, true, 80.0)));
  col.run_for(rec, 5s, false);
  col.run_for(rec, 300ms, false);

  // Per leg: the first sample with policy 8 is a heel strike of that leg; the rollout runs for
  // one cycle (up to the next heel strike), then the leg runs the mean (8/0, K_P 75).
  for (std::size_t leg = 0; leg < 2; ++leg) {
    std::optional<std::uint64_t> first, reverted;
    for (const auto& [seq, d] : rec.desired) {
      if (!first && d.policy[leg] == 8) {
        first = seq;
        EXPECT_EQ(d.rollout[leg], 2u);
      }
      if (first && !reverted && d.rollout[leg] == 0) reverted = seq;
    }
    ASSERT_TRUE(first.has_value()) << "policy 8 never ran on leg " << leg;
    ASSERT_TRUE(reverted.has_value()) << "the rollout never ended on leg " << leg;
    const auto hs1 = rec.phases.find(*first);
    ASSERT_NE(hs1, rec.phases.end());
    EXPECT_NE(hs1->second.heel_strikes & (1u << leg), 0) << "switched outside a heel strike";
    const auto hs2 = rec.phases.find(*reverted);
    ASSERT_NE(hs2, rec.phases.end());
    EXPECT_NE(hs2->second.heel_strikes & (1u << leg), 0) << "reverted outside a heel strike";
    // No heel strike of this leg between the switch and the revert: exactly one cycle.
    for (auto it = std::next(hs1); it != hs2; ++it) {
      EXPECT_EQ(it->second.heel_strikes & (1u << leg), 0) << "rollout ran more than one cycle";
    }
    const auto during = rec.desired.find(*first + 10);
    const auto after = rec.desired.find(*reverted + 10);
    ASSERT_NE(during, rec.desired.end());
    ASSERT_NE(after, rec.desired.end());
    const std::size_t hip = leg == 0 ? 0 : 2;
    EXPECT_NEAR(during->second.kp[hip], 80.0, 1e-6);
    EXPECT_NEAR(after->second.kp[hip], 75.0, 1e-6);
    EXPECT_EQ(after->second.policy[leg], 8u);

    // Exactly one CycleRecord of the rollout for this leg, matching the switch.
    int rollout_records = 0;
    for (const exo::CycleRecord& r : rec.records) {
      if (r.leg() == leg && r.policy_id() == 8 && r.rollout_id() == 2) {
        ++rollout_records;
        EXPECT_EQ(r.first_seq(), *first);
        EXPECT_EQ(r.last_seq() + 1, *reverted);
        EXPECT_NEAR(r.points()[50].kp_nm_per_rad()[hip], 80.0, 1e-6);
      }
    }
    EXPECT_EQ(rollout_records, 1) << "leg " << leg;
  }

  // The mean of the accepted policy was persisted (policy 8, K_P 75).
  const motion::LoadedPolicy saved = motion::load_policy_file(rig.policy_file());
  ASSERT_TRUE(saved.ok()) << saved.status.message;
  EXPECT_EQ(saved.policy.policy_id, 8u);
  EXPECT_EQ(saved.pilot, "tester");
  EXPECT_NEAR(saved.policy.joints[0].gain_weights[0], 75.0, 1e-12);
  EXPECT_FALSE(saved.policy.exploring);
}

// Start-up only: no chain needed, the configured line says which policy was chosen.
TEST(TrajectoryProcesses, RefusesADamagedPolicyFileAndLoadsAGoodOne) {
  Rig rig("file");
  const motion::MotionConfig motion_config = deployed_motion_config();
  {
    std::ofstream(rig.policy_file()) << "exo-motion-policy 1\npilot tester\npolicy_id 4\n";
    Process tr = rig.trajectory();
    const std::int64_t until = rt::now_ns() + 10'000'000'000;
    while (rig.trajectory_log().find("event=configured") == std::string::npos &&
           rt::now_ns() < until) {
      usleep(50'000);
    }
    const std::string log = rig.trajectory_log();
    EXPECT_NE(log.find("event=policy_file_refused"), std::string::npos) << log;
    EXPECT_NE(log.find("start_policy=\"imitation of"), std::string::npos) << log;
    EXPECT_TRUE(tr.running()) << "a damaged policy file must not stop the service";
    tr.kill(SIGTERM);
    EXPECT_EQ(tr.wait(5s), 0);
  }
  {
    motion::Policy good;
    ASSERT_TRUE(
        trajectory::from_policy_sample(sample_policy(motion_config, 42, 0, false, 66.0), good));
    ASSERT_TRUE(motion::save_policy_file(rig.policy_file(), good, "tester").ok());
    std::remove((rig.dir + "/trajectory.log").c_str());
    Process tr = rig.trajectory();
    const std::int64_t until = rt::now_ns() + 10'000'000'000;
    while (rig.trajectory_log().find("event=configured") == std::string::npos &&
           rt::now_ns() < until) {
      usleep(50'000);
    }
    const std::string log = rig.trajectory_log();
    EXPECT_EQ(log.find("event=policy_file_refused"), std::string::npos) << log;
    EXPECT_NE(log.find("start_policy=\"file " + rig.policy_file() + "\" policy_id=42"),
              std::string::npos)
        << log;
    tr.kill(SIGTERM);
    EXPECT_EQ(tr.wait(5s), 0);
  }
}

}  // namespace
}  // namespace exo
