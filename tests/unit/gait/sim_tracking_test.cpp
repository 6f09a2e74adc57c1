// The phase estimator fed in-process by the simulator's foot switches at 1 kHz (deterministic,
// no DDS, no CAN) and scored against the simulator's true gait phase: the same claims as the
// process test tests/integration/gait_phase_tracking_process_test.cpp (three steps to lock,
// < 0.1 rad RMS, frequency error < 2 %, re-lock within two steps of a 20 % cadence change, a
// missed heel strike does not derail it), on the estimator and simulator alone. Phase
// convention and step definition: gait_tracking.hpp.

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "config/config.hpp"
#include "gait/phase_estimator.hpp"
#include "gait_tracking.hpp"
#include "sim/simulator.hpp"

namespace exo::gait {
namespace {

using testing::Estimate;
using testing::Scored;
using testing::TruthSeries;

constexpr double kFrameS = 0.001;  // SensorFrame period of exo_can_io
constexpr double kRmsLimitRad = 0.1;
constexpr double kFrequencyLimit = 0.02;

sim::SimConfig shipped_sim() {
  const std::string root = EXO_SOURCE_DIR;
  return config::load_file<sim::SimConfig>(root + "/deploy/config/sim_physics.yaml");
}

PhaseEstimatorConfig shipped_estimator() {
  const std::string root = EXO_SOURCE_DIR;
  config::Document doc = config::Document::load_file(root + "/deploy/config/gait_phase.yaml");
  const PhaseEstimatorConfig c = PhaseEstimatorConfig::from_config(doc.root().child("gait_phase"));
  return c;
}

struct WalkRun {
  TruthSeries truth;
  std::vector<Estimate> estimates;
  std::vector<double> strikes;
  std::vector<Scored> scored;
  std::uint64_t hidden = 0;
  GaitCounters counters;
};

// Walks for `duration_s`; `at_frame(sim, t)` may inject something before each frame.
template <typename Inject>
WalkRun walk(const sim::SimConfig& sc, double duration_s, Inject at_frame) {
  sim::Simulator simulator(sc);
  PhaseEstimator estimator(shipped_estimator());
  WalkRun r;
  const auto frames = static_cast<long>(duration_s / kFrameS);
  for (long k = 0; k <= frames; ++k) {
    const double t = static_cast<double>(k) * kFrameS;
    if (k > 0) simulator.step(kFrameS);
    at_frame(simulator, t);
    const sim::GroundTruth& g = simulator.truth();
    r.truth.add(g.time_s, g.gait_phase_rad[0], g.gait_phase_rad[1]);
    GaitInput in;
    in.stamp_ns = static_cast<std::int64_t>(std::llround(g.time_s * 1e9));
    for (std::size_t l = 0; l < kLegs; ++l) {
      in.heel_contact[l] = simulator.sensors().heel_contact[l];
      in.toe_contact[l] = simulator.sensors().toe_contact[l];
    }
    const GaitOutput& out = estimator.update(in);
    Estimate e;
    e.t_s = g.time_s;
    for (std::size_t j = 0; j < kJoints; ++j) e.phase_rad[j] = out.phase_rad(static_cast<int>(j));
    e.omega_rad_s = out.omega_rad_s;
    e.state = static_cast<std::uint8_t>(out.state);
    r.estimates.push_back(e);
  }
  r.strikes = r.truth.heel_strikes();
  r.scored =
      testing::score(r.estimates, r.truth, r.strikes, estimator.config().knee_phase_bias_rad);
  r.hidden = simulator.hidden_heel_strikes(Leg::kRight) + simulator.hidden_heel_strikes(Leg::kLeft);
  r.counters = estimator.output().counters;
  return r;
}

// Steady cadence: the profile's stride-to-stride period variability off (the amplitude
// variability and the foot-switch chatter stay), so that omega_true is one number.
sim::SimConfig steady_sim() {
  sim::SimConfig sc = shipped_sim();
  sc.profile.period_std_frac = 0.0;
  return sc;
}

// Lock criterion of the cadence change (see steps_to_relock): RMS over two strides.
constexpr std::size_t kLockWindowSteps = 4;

TEST(SimTracking, LocksWithinThreeStepsAndRelocksWithinTwoStepsOfACadenceChange) {
  sim::SimConfig sc = steady_sim();
  constexpr double kChangeAtS = 15.0;
  sc.cadence_changes = {{kChangeAtS, 1.2}};
  const WalkRun r = walk(sc, 25.0, [](sim::Simulator&, double) {});
  ASSERT_GT(r.strikes.size(), 40u);

  // Steady cadence: from the end of the third step after the start to the change.
  const std::size_t change = testing::first_strike_at_or_after(r.strikes, kChangeAtS);
  ASSERT_LT(change + 12, r.strikes.size());
  const double steady0 = r.strikes[3];
  const double change_s = r.strikes[change];
  const double rms = testing::rms_phase_error(r.scored, steady0, change_s);
  const double f_rms = testing::rms_frequency_error(r.scored, steady0, change_s);
  // The change is real: the steps after it are 20 % shorter.
  const double before = r.strikes[change] - r.strikes[change - 4];
  const double after = r.strikes[change + 4] - r.strikes[change];
  EXPECT_NEAR(before / after, 1.2, 0.01);

  const std::size_t relock =
      testing::steps_to_relock(r.scored, r.strikes, change, kLockWindowSteps, kRmsLimitRad);
  const std::vector<double> per_step = testing::step_rms_after(r.scored, r.strikes, change);
  const double below_s = testing::time_to_stay_below(r.scored, change_s, 1e9, kRmsLimitRad);
  const double after0 = r.strikes[change + 2];
  const double rms_after = testing::rms_phase_error(r.scored, after0, 1e9);
  const double f_after0 = r.strikes[change + 3];
  const double f_rms_after = testing::rms_frequency_error(r.scored, f_after0, 1e9);
  std::printf(
      "steady: phase RMS %.4f rad, frequency RMS %.2f %%; cadence x1.2 at %.3f s: re-locked "
      "after %zu steps; per-step RMS",
      rms, 100.0 * f_rms, change_s, relock);
  for (std::size_t k = 0; k < 5 && k < per_step.size(); ++k) std::printf(" %.3f", per_step[k]);
  std::printf(
      " rad; |error| < 0.1 rad from %.3f s after the change (2 steps = %.3f s); from step 3: "
      "phase RMS %.4f rad; from step 4: frequency RMS %.2f %%\n",
      below_s, r.strikes[change + 2] - change_s, rms_after, 100.0 * f_rms_after);
  EXPECT_LT(rms, kRmsLimitRad);
  EXPECT_LT(f_rms, kFrequencyLimit);
  EXPECT_LE(relock, 2u) << "did not re-lock within two steps of the cadence change";
  // No causal estimator is locked in the step the change happens: the test stays sensitive.
  EXPECT_GE(relock, 1u);
  EXPECT_LT(rms_after, kRmsLimitRad);
  EXPECT_LT(f_rms_after, kFrequencyLimit);
}

TEST(SimTracking, TracksTheShippedStrideToStrideVariability) {
  // The shipped profile: each step's period drawn with a 2 % spread, which no estimator can
  // foresee; the phase bound still holds, and omega is unbiased on average. The per-sample
  // frequency error against each step's own period is printed (it is about the spread).
  const WalkRun r = walk(shipped_sim(), 20.0, [](sim::Simulator&, double) {});
  ASSERT_GT(r.strikes.size(), 30u);
  const double t0 = r.strikes[3];
  const double rms = testing::rms_phase_error(r.scored, t0, 1e9);
  const double f_mean = testing::mean_frequency_error(r.scored, t0, 1e9);
  const double f_rms = testing::rms_frequency_error(r.scored, t0, 1e9);
  std::printf(
      "2 %% stride-to-stride variability: phase RMS %.4f rad, mean frequency error %+.2f %%, "
      "per-step frequency RMS %.2f %%\n",
      rms, 100.0 * f_mean, 100.0 * f_rms);
  EXPECT_LT(rms, kRmsLimitRad);
  EXPECT_LT(std::abs(f_mean), kFrequencyLimit);
}

TEST(SimTracking, MissedHeelStrikeDoesNotDerailTheEstimate) {
  const sim::SimConfig sc = steady_sim();
  constexpr double kMissAtS = 10.0;
  bool injected = false;
  const WalkRun r = walk(sc, 18.0, [&](sim::Simulator& s, double t) {
    if (!injected && t >= kMissAtS) {
      s.miss_next_heel_strike(Leg::kLeft);
      injected = true;
    }
  });
  ASSERT_EQ(r.hidden, 1u) << "the simulator did not hide a heel strike";
  EXPECT_EQ(r.counters.missed_heel_strikes, 1u) << "the estimator did not notice the miss";
  std::size_t lost = 0;
  for (const Scored& s : r.scored) lost += s.state == static_cast<std::uint8_t>(GaitState::kLost);
  EXPECT_GT(lost, 0u);
  EXPECT_EQ(r.scored.back().state, static_cast<std::uint8_t>(GaitState::kWalking));

  const std::size_t miss = testing::first_strike_at_or_after(r.strikes, kMissAtS);
  ASSERT_LT(miss + 6, r.strikes.size());
  // The hidden strike is the first left one after kMissAtS: strikes[miss] or strikes[miss + 1];
  // the episode covers it, the free-running step and the next stride.
  const double episode0 = r.strikes[miss];
  const double episode1 = r.strikes[miss + 4];
  const double max_err = testing::max_phase_error(r.scored, episode0, episode1);
  const double rms_during = testing::rms_phase_error(r.scored, episode0, episode1);
  const double rms_after = testing::rms_phase_error(r.scored, episode1, 1e9);
  const double f_during = testing::rms_frequency_error(r.scored, episode0, episode1);
  const double f_after = testing::rms_frequency_error(r.scored, episode1, 1e9);
  std::printf(
      "missed left heel strike: over 4 steps max |error| %.3f rad, RMS %.4f rad, frequency RMS "
      "%.2f %%; after: RMS %.4f rad, frequency RMS %.2f %%\n",
      max_err, rms_during, 100.0 * f_during, rms_after, 100.0 * f_after);
  // Not derailed: the phase stays within the steady-state bound through the miss (it free-runs
  // on omega), and the frequency is not disturbed by the long stride that spans the miss.
  EXPECT_LT(rms_during, kRmsLimitRad);
  EXPECT_LT(max_err, kRmsLimitRad);
  EXPECT_LT(f_during, kFrequencyLimit);
  EXPECT_LT(rms_after, kRmsLimitRad);
  EXPECT_LT(f_after, kFrequencyLimit);
}

}  // namespace
}  // namespace exo::gait
