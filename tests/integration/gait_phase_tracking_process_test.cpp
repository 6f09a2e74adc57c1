// exo_gait_phase behind exo_sim + exo_can_io (real processes, virtual CAN, shared-memory DDS),
// scored against exo_sim's ground truth (its CSV log, gait_phase_<leg>_rad per row):
//  - after three steps at steady cadence the phase error is below 0.1 rad RMS and the
//    frequency error below 2 % (RMS of omega / omega_true - 1);
//  - after a 20 % cadence change (sim.cadence_changes) the estimate re-locks within two steps;
//  - a missed heel strike (fault missed_heel_strike: the heel switch stays open through one
//    stance) does not derail it.
// "Steady cadence" is the shipped flat_walking profile with its 2 % stride-to-stride period
// variability off (one true omega; with it on, no estimator can foresee each step's period and
// the per-sample frequency error is about the spread itself); the missed-heel-strike run keeps
// the shipped profile as it is.
//
// Lining up the two sides: a GaitPhase carries the seq and source_stamp_ns of its SensorFrame,
// and source_stamp_ns is the CLOCK_MONOTONIC time of the SYNC that sampled the sensors; each
// ground-truth row carries the CLOCK_MONOTONIC time of the simulator state it logs (mono_ns),
// 1000 rows per second. The true phase at a GaitPhase is the truth interpolated at its
// source_stamp_ns (the sensors answer the SYNC within the same cycle; at about 5.7 rad/s a
// 100 us offset is 6e-4 rad). Phase convention (the estimator's Eq. 14 reference to the left
// leg vs the simulator's per-leg phase) and the definition of a step: tests/unit/gait/
// gait_tracking.hpp. The same claims on the estimator alone, in-process and deterministic:
// tests/unit/gait/sim_tracking_test.cpp.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "dds/rt_endpoints.hpp"
#include "exo_types/gait_phasePubSubTypes.h"
#include "gait_tracking.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using gait::testing::Estimate;
using gait::testing::Scored;
using gait::testing::TruthSeries;
using test::Process;
using namespace std::chrono_literals;

constexpr double kRmsLimitRad = 0.1;
constexpr double kFrequencyLimit = 0.02;
constexpr std::uint8_t kLost = 2;     // exo::GAIT_LOST
constexpr std::uint8_t kWalking = 1;  // exo::GAIT_WALKING
// Lock criterion after the cadence change (gait_tracking.hpp, steps_to_relock): the RMS bound
// over two strides.
constexpr std::size_t kLockWindowSteps = 4;

struct Rig {
  int domain = test::unique_domain_id();
  std::string dir, tag, sim_cfg, io_cfg, gp_cfg, truth;

  Rig(const std::string& name, const std::string& sim_extra) {
    dir = "/tmp/exo_gaittrack_test_" + std::to_string(getpid()) + "_" + name;
    std::system(("mkdir -p " + dir).c_str());
    truth = dir + "/truth.csv";
    tag = "k" + std::to_string(getpid()) + name;
    const std::string buses = "  buses:\n    actuators: {backend: virtual, virtual: {name: " + tag +
                              "_act}}\n    sensors: {backend: virtual, virtual: {name: " + tag +
                              "_sen}}\n";
    const std::string dds = "dds: {domain_id: " + std::to_string(domain) + "}\n";
    sim_cfg = dir + "/sim.yaml";
    std::ofstream(sim_cfg) << dds << "sim:\n"
                           << buses << "  ground_truth_csv: " << truth
                           << "\n  ground_truth_rate_hz: 1000\n"
                           << sim_extra;
    io_cfg = dir + "/can_io.yaml";
    std::ofstream(io_cfg) << dds << "can_io:\n" << buses << "  master: {startup_grace_ms: 1500}\n";
    // The shipped estimator settings (deploy/config/gait_phase.yaml are the code's defaults).
    gp_cfg = dir + "/gait_phase.yaml";
    std::ofstream(gp_cfg) << dds;
  }
  ~Rig() {
    // The virtual buses' shared memory outlives the killed processes.
    std::system(
        ("rm -rf " + dir + " /dev/shm/exo_vbus_" + tag + "_act /dev/shm/exo_vbus_" + tag + "_sen")
            .c_str());
  }

  Process sim() const {
    return Process({EXO_SIM_BIN, "--config", sim_cfg, "--log-level", "info"}, dir + "/sim.log");
  }
  Process can_io() const {
    return Process({EXO_CAN_IO_BIN, "--config", io_cfg, "--log-level", "warn"},
                   dir + "/can_io.log");
  }
  Process gait_phase() const {
    return Process({EXO_GAIT_PHASE_BIN, "--config", gp_cfg, "--log-level", "warn"},
                   dir + "/gait_phase.log");
  }
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) out.push_back(c);
  return out;
}

// The truth on the CLOCK_MONOTONIC time axis [s], and the simulator time of the first row.
struct Truth {
  TruthSeries series;
  double sim_minus_mono_s = 0.0;  // simulator time_s - mono time of the same row
};

Truth read_truth(const std::string& path) {
  Truth t;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  int c_time = -1, c_mono = -1, c_right = -1, c_left = -1;
  for (int i = 0; i < static_cast<int>(header.size()); ++i) {
    const std::string& h = header[static_cast<std::size_t>(i)];
    if (h == "time_s") c_time = i;
    if (h == "mono_ns") c_mono = i;
    if (h == "gait_phase_right_rad") c_right = i;
    if (h == "gait_phase_left_rad") c_left = i;
  }
  EXPECT_TRUE(c_time >= 0 && c_mono >= 0 && c_right >= 0 && c_left >= 0)
      << "ground-truth columns missing: " << line;
  if (c_time < 0 || c_mono < 0 || c_right < 0 || c_left < 0) return t;
  bool first = true;
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = split(line);
    if (cells.size() != header.size()) continue;  // torn last line
    const auto at = [&](int c) { return cells[static_cast<std::size_t>(c)]; };
    const double mono_s = static_cast<double>(std::stoll(at(c_mono))) * 1e-9;
    if (first) {
      t.sim_minus_mono_s = std::stod(at(c_time)) - mono_s;
      first = false;
    }
    t.series.add(mono_s, std::stod(at(c_right)), std::stod(at(c_left)));
  }
  return t;
}

struct Recording {
  Truth truth;
  std::vector<Estimate> estimates;
  std::vector<double> strikes;  // true heel strikes, mono time [s]
  std::vector<Scored> scored;
  double first_estimate_s = 0.0;
  std::uint64_t drops = 0;
};

// Starts the chain, records every GaitPhase until the simulator has run `sim_duration_s`, stops
// the simulator cleanly (so the CSV is complete) and scores the estimates.
Recording record(const Rig& rig, double sim_duration_s) {
  Recording rec;
  Process sim = rig.sim();
  Process io = rig.can_io();
  Process gp = rig.gait_phase();
  dds::DdsConfig c;
  c.domain_id = rig.domain;
  c.participant_name = "tracking_observer";
  dds::Participant participant(c);
  dds::Wakeup wake;
  dds::RtReader<exo::GaitPhasePubSubType> phases(participant, dds::topics::kGaitPhase,
                                                 dds::TopicClass::kRealTime, &wake);
  const std::int64_t started = rt::now_ns();
  const auto until = started + static_cast<std::int64_t>(sim_duration_s * 1e9);
  const auto give_up = started + static_cast<std::int64_t>((sim_duration_s + 30.0) * 1e9);
  exo::GaitPhase p;
  while (rt::now_ns() < until && rt::now_ns() < give_up) {
    (void)dds::Wakeup::wait_any({wake.fd()}, 10'000'000);
    wake.drain();
    while (phases.take(p)) {
      Estimate e;
      e.t_s = static_cast<double>(p.source_stamp_ns()) * 1e-9;
      for (std::size_t j = 0; j < 4; ++j) e.phase_rad[j] = p.phase_rad()[j];
      e.omega_rad_s = p.omega_rad_s();
      e.state = static_cast<std::uint8_t>(p.state());
      rec.estimates.push_back(e);
    }
  }
  rec.drops = phases.queue_drops();
  EXPECT_TRUE(gp.running());
  EXPECT_TRUE(io.running());
  EXPECT_TRUE(sim.running());
  sim.kill(SIGINT);
  EXPECT_EQ(sim.wait(10s), std::optional<int>(0)) << "exo_sim did not stop cleanly";
  rec.truth = read_truth(rig.truth);
  rec.strikes = rec.truth.series.heel_strikes();
  if (!rec.estimates.empty()) rec.first_estimate_s = rec.estimates.front().t_s;
  // Default settings: knee_phase_bias_rad 0 (deploy/config/gait_phase.yaml).
  rec.scored = gait::testing::score(rec.estimates, rec.truth.series, rec.strikes, 0.0);
  return rec;
}

// The shipped flat_walking profile with its stride-to-stride period variability off (steady
// cadence: one true omega), written next to the rig's configs; "" if the key is not found.
std::string steady_profile(const std::string& dir) {
  std::ifstream in(std::string(EXO_SOURCE_DIR) + "/deploy/profiles/flat_walking.yaml");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex key(R"(period_std_frac:\s*[0-9.eE+-]+)");
  if (!std::regex_search(text, key)) return "";
  const std::string path = dir + "/flat_walking_steady.yaml";
  std::ofstream(path) << std::regex_replace(text, key, "period_std_frac: 0.0");
  return path;
}

// Simulator time of a mono time, for the messages.
double sim_s(const Recording& r, double mono_s) { return mono_s + r.truth.sim_minus_mono_s; }

TEST(GaitPhaseTracking, LocksAtSteadyCadenceAndRelocksWithinTwoStepsOfA20PercentChange) {
  constexpr double kChangeAtSimS = 12.0;
  const std::string dir = "/tmp/exo_gaittrack_profile_" + std::to_string(getpid());
  std::system(("mkdir -p " + dir).c_str());
  const std::string profile = steady_profile(dir);
  ASSERT_FALSE(profile.empty()) << "flat_walking.yaml has no period_std_frac";
  const Rig rig("cadence",
                "  profile: " + profile + "\n  cadence_changes: [{at_s: 12.0, factor: 1.2}]\n");
  const Recording r = record(rig, 23.0);
  std::system(("rm -rf " + dir).c_str());
  ASSERT_GT(r.estimates.size(), 10000u) << "too few GaitPhase samples";
  ASSERT_GT(r.scored.size(), 10000u) << "GaitPhase and ground truth do not overlap";

  // Steady cadence: from the end of the third step after the first GaitPhase to the change.
  const std::size_t s0 = gait::testing::first_strike_at_or_after(r.strikes, r.first_estimate_s);
  const double change_mono = kChangeAtSimS - r.truth.sim_minus_mono_s;
  const std::size_t change = gait::testing::first_strike_at_or_after(r.strikes, change_mono);
  ASSERT_LT(s0 + 3 + 6, change) << "fewer than six steady steps before the change";
  ASSERT_LT(change + 10, r.strikes.size()) << "too few steps after the change";
  const double steady0 = r.strikes[s0 + 3];
  const double change_s = r.strikes[change];
  const double rms = gait::testing::rms_phase_error(r.scored, steady0, change_s);
  const double f_rms = gait::testing::rms_frequency_error(r.scored, steady0, change_s);
  const double f_mean = gait::testing::mean_frequency_error(r.scored, steady0, change_s);

  // The change happened: the four steps after it are about 1 / 1.2 as long as the four before.
  const double before = r.strikes[change] - r.strikes[change - 4];
  const double after = r.strikes[change + 4] - r.strikes[change];
  EXPECT_NEAR(before / after, 1.2, 0.06);

  const std::size_t relock =
      gait::testing::steps_to_relock(r.scored, r.strikes, change, kLockWindowSteps, kRmsLimitRad);
  const std::vector<double> per_step = gait::testing::step_rms_after(r.scored, r.strikes, change);
  const double below_s = gait::testing::time_to_stay_below(r.scored, change_s, 1e12, kRmsLimitRad);
  const double rms_after = gait::testing::rms_phase_error(r.scored, r.strikes[change + 2], 1e12);
  const double f_rms_after =
      gait::testing::rms_frequency_error(r.scored, r.strikes[change + 3], 1e12);
  std::printf(
      "GaitPhase %zu (observer drops %llu), scored %zu; first at sim t %.2f s.\n"
      "steady (sim t %.2f .. %.2f s): phase RMS %.4f rad, frequency RMS %.2f %%, mean %+.2f %%\n"
      "cadence x1.2 at sim t %.2f s (step ratio %.3f): re-locked after %zu steps; per-step RMS",
      r.estimates.size(), static_cast<unsigned long long>(r.drops), r.scored.size(),
      sim_s(r, r.first_estimate_s), sim_s(r, steady0), sim_s(r, change_s), rms, 100.0 * f_rms,
      100.0 * f_mean, sim_s(r, change_s), before / after, relock);
  for (std::size_t k = 0; k < 5 && k < per_step.size(); ++k) std::printf(" %.3f", per_step[k]);
  std::printf(
      " rad; |error| < 0.1 rad from %.3f s after the change (2 steps = %.3f s)\nfrom step 3: "
      "phase RMS %.4f rad; from step 4: frequency RMS %.2f %%\n",
      below_s, r.strikes[change + 2] - change_s, rms_after, 100.0 * f_rms_after);
  EXPECT_LT(rms, kRmsLimitRad);
  EXPECT_LT(f_rms, kFrequencyLimit);
  EXPECT_LE(relock, 2u) << "did not re-lock within two steps of the cadence change";
  // No causal estimator is locked in the step the change happens: the test stays sensitive.
  EXPECT_GE(relock, 1u) << "the cadence change left no trace";
  EXPECT_LT(rms_after, kRmsLimitRad);
  EXPECT_LT(f_rms_after, kFrequencyLimit);
}

TEST(GaitPhaseTracking, MissedHeelStrikeDoesNotDerailTheEstimate) {
  constexpr double kMissAtSimS = 9.0;
  const Rig rig("miss", "  faults: [{at_s: 9.0, kind: missed_heel_strike, leg: left}]\n");
  const Recording r = record(rig, 16.0);
  ASSERT_GT(r.scored.size(), 8000u) << "GaitPhase and ground truth do not overlap";

  // The estimator noticed the miss (state lost), and walks again at the end.
  std::size_t lost = 0;
  for (const Estimate& e : r.estimates) lost += e.state == kLost;
  EXPECT_GT(lost, 0u) << "GaitPhase never reported lost: was the heel strike hidden?";
  EXPECT_EQ(r.estimates.back().state, kWalking);

  const double miss_mono = kMissAtSimS - r.truth.sim_minus_mono_s;
  const std::size_t miss = gait::testing::first_strike_at_or_after(r.strikes, miss_mono);
  ASSERT_LT(miss + 6, r.strikes.size());
  // The hidden strike is the first left one after 9 s, strikes[miss] or strikes[miss + 1]; the
  // episode covers it, the free-running step and the next stride.
  const double episode0 = r.strikes[miss];
  const double episode1 = r.strikes[miss + 4];
  const double max_err = gait::testing::max_phase_error(r.scored, episode0, episode1);
  const double rms_during = gait::testing::rms_phase_error(r.scored, episode0, episode1);
  const double rms_after = gait::testing::rms_phase_error(r.scored, episode1, 1e12);
  const double f_during = gait::testing::mean_frequency_error(r.scored, episode0, episode1);
  const double f_after = gait::testing::mean_frequency_error(r.scored, episode1, 1e12);
  std::printf(
      "missed left heel strike after sim t %.2f s (shipped profile, 2 %% stride variability): "
      "GaitPhase lost in %zu samples; over the 4 steps from sim t %.2f s max |error| %.3f rad, "
      "RMS %.4f rad, mean frequency error %+.2f %%; after: RMS %.4f rad, mean frequency error "
      "%+.2f %%\n",
      kMissAtSimS, lost, sim_s(r, episode0), max_err, rms_during, 100.0 * f_during, rms_after,
      100.0 * f_after);
  // Not derailed: the phase keeps the lock bound through the miss (it free-runs on omega), and
  // the long stride that spans the miss does not pull omega away.
  EXPECT_LT(rms_during, kRmsLimitRad);
  EXPECT_LT(rms_after, kRmsLimitRad);
  EXPECT_LT(std::abs(f_during), kFrequencyLimit);
  EXPECT_LT(std::abs(f_after), kFrequencyLimit);
}

}  // namespace
}  // namespace exo
