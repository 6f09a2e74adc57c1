#include "gait/phase_estimator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "alloc_counter.hpp"  // exo_test_alloc: counts global operator new

namespace exo::gait {
namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kStartNs = 5'000'000'000;  // arbitrary CLOCK_MONOTONIC origin

std::int64_t to_ns(double s) { return kStartNs + static_cast<std::int64_t>(std::llround(s * 1e9)); }

// Ground truth of a synthetic walk: left heel strikes at t_k (reference phase 0), right heel
// strikes half a stride later (reference phase pi), the reference phase linear in between.
// Foot switches: heel closed from its heel strike for 35 % of the stride, toe closed from 8 % to
// 60 %; before its first heel strike a foot stands flat and lifts 40 % of a stride earlier;
// after its last heel strike it stays flat (the pilot stops).
class SyntheticGait {
 public:
  struct Options {
    double first_strike_s = 1.0;
    double jitter_s = 0.0;  // std dev of the switch closing time vs the truth
    unsigned seed = 7;
    double chatter_s = 0.0;         // heel flickers 1 ms on/off for this long at each strike
    std::vector<int> missing_left;  // indices of left strikes whose heel switch never closes
    std::vector<int> bounce_left;   // left strikes whose heel re-opens at +30 ms for 30 ms
  };

  SyntheticGait(std::vector<double> strides, Options opt)
      : strides_(std::move(strides)), opt_(opt) {
    std::mt19937 rng(opt.seed);
    std::normal_distribution<double> jitter(0.0, 1.0);
    double t = opt.first_strike_s;
    for (double T : strides_) {
      left_.push_back(t);
      right_.push_back(t + 0.5 * T);
      t += T;
    }
    left_.push_back(t);  // closing heel strike of the last stride
    for (std::size_t k = 0; k < left_.size(); ++k) {
      left_switch_.push_back(left_[k] + opt.jitter_s * jitter(rng));
    }
    for (std::size_t k = 0; k < right_.size(); ++k) {
      right_switch_.push_back(right_[k] + opt.jitter_s * jitter(rng));
    }
  }

  double end_s() const { return left_.back(); }
  const std::vector<double>& left_strikes() const { return left_; }
  const std::vector<double>& right_strikes() const { return right_; }

  /// Reference (left-leg) phase at time t, valid between the first and last left heel strike.
  double truth_phase(double t) const {
    for (std::size_t k = 0; k + 1 < left_.size(); ++k) {
      if (t >= left_[k] && t < left_[k + 1]) {
        return kTwoPi * (t - left_[k]) / (left_[k + 1] - left_[k]);
      }
    }
    return 0.0;
  }
  /// True stride frequency at time t [rad/s].
  double truth_omega(double t) const {
    for (std::size_t k = 0; k + 1 < left_.size(); ++k) {
      if (t >= left_[k] && t < left_[k + 1]) return kTwoPi / (left_[k + 1] - left_[k]);
    }
    return kTwoPi / strides_.back();
  }

  GaitInput sample(double t) const {
    GaitInput in;
    in.stamp_ns = to_ns(t);
    foot(t, left_switch_, true, in.heel_contact[1], in.toe_contact[1]);
    foot(t, right_switch_, false, in.heel_contact[0], in.toe_contact[0]);
    return in;
  }

 private:
  double stride_at(std::size_t k) const { return strides_[std::min(k, strides_.size() - 1)]; }
  static bool contains(const std::vector<int>& v, std::size_t k) {
    return std::find(v.begin(), v.end(), static_cast<int>(k)) != v.end();
  }
  void foot(double t, const std::vector<double>& hs, bool left, bool& heel, bool& toe) const {
    const double T0 = stride_at(0);
    if (t < hs.front()) {  // standing flat, then the first swing
      const bool flat = t < hs.front() - 0.4 * T0;
      heel = toe = flat;
      return;
    }
    std::size_t k = 0;
    while (k + 1 < hs.size() && t >= hs[k + 1]) ++k;
    const double T = stride_at(k);
    const double s = t - hs[k];
    const bool last = k + 1 == hs.size();
    heel = last ? true : s < 0.35 * T;
    toe = last ? s >= 0.08 * T : (s >= 0.08 * T && s < 0.6 * T);
    if (left && contains(opt_.missing_left, k)) heel = false;
    if (left && contains(opt_.bounce_left, k) && s >= 0.030 && s < 0.060) heel = false;
    if (s < opt_.chatter_s) heel = (static_cast<long>(std::floor(s * 1000.0)) % 2) == 0;
  }

  std::vector<double> strides_;
  Options opt_;
  std::vector<double> left_, right_, left_switch_, right_switch_;
};

PhaseEstimatorConfig test_config() {
  PhaseEstimatorConfig c;
  c.nominal_period_s = 1.2;  // deliberately off: the walks below have 1.0 s strides
  return c;
}

// Per-sample record of a run.
struct Trace {
  std::vector<double> t;
  std::vector<GaitOutput> out;
  std::vector<double> err;  // worst phase error over the four joints [rad]
  std::vector<double> omega_rel_err;
};

Trace run(const SyntheticGait& gait, PhaseEstimator& est, double until_s) {
  Trace tr;
  const JointVector offsets = desired_offsets(est.config().knee_phase_bias_rad);
  for (double t = 0.0; t <= until_s + 1e-9; t += 0.001) {
    const GaitOutput& o = est.update(gait.sample(t));
    tr.t.push_back(t);
    tr.out.push_back(o);
    const double truth = gait.truth_phase(t);
    double worst = 0.0;
    for (Eigen::Index i = 0; i < 4; ++i) {
      worst = std::max(worst, std::abs(wrap_error(o.phase_rad(i) - (truth + offsets(i)))));
    }
    tr.err.push_back(worst);
    tr.omega_rel_err.push_back(std::abs(o.omega_rad_s / gait.truth_omega(t) - 1.0));
  }
  return tr;
}

double rms_between(const Trace& tr, double from_s, double to_s) {
  double sum = 0.0;
  int n = 0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.t[k] >= from_s && tr.t[k] < to_s) {
      sum += tr.err[k] * tr.err[k];
      ++n;
    }
  }
  return n == 0 ? 1e9 : std::sqrt(sum / n);
}

double max_between(const std::vector<double>& v, const Trace& tr, double from_s, double to_s) {
  double worst = 0.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.t[k] >= from_s && tr.t[k] < to_s) worst = std::max(worst, v[k]);
  }
  return worst;
}

// Time of the n-th heel strike (either foot, 1-based) of the synthetic walk.
double nth_strike(const SyntheticGait& g, std::size_t n) {
  std::vector<double> all = g.left_strikes();
  all.insert(all.end(), g.right_strikes().begin(), g.right_strikes().end());
  std::sort(all.begin(), all.end());
  return all.at(n - 1);
}

TEST(PhaseEstimator, LocksToSteadyGaitWithinThreeSteps) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.004;
  const SyntheticGait gait(std::vector<double>(12, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  const double after_three = nth_strike(gait, 3);
  const double rms = rms_between(tr, after_three, gait.end_s());
  ::testing::Test::RecordProperty("rms_rad", std::to_string(rms));
  EXPECT_LT(rms, 0.1);
  EXPECT_EQ(tr.out.back().state, GaitState::kWalking);
}

TEST(PhaseEstimator, FrequencyErrorBelowTwoPercentAtSteadyState) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.004;
  const SyntheticGait gait(std::vector<double>(15, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  const double worst = max_between(tr.omega_rel_err, tr, nth_strike(gait, 4), gait.end_s());
  ::testing::Test::RecordProperty("worst_omega_rel_err", std::to_string(worst));
  EXPECT_LT(worst, 0.02);
}

void expect_relock(double new_period) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.002;
  std::vector<double> strides(8, 1.0);
  strides.insert(strides.end(), 8, new_period);
  const SyntheticGait gait(strides, opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  const double change = gait.left_strikes()[8];  // first left strike of the new cadence
  // Heel strikes after the change: the right one at change + T/2, the left one at change + T.
  // The first stride measured after the change straddles it, so omega is still off at the
  // second strike; re-locked means: once the second strike's correction has been absorbed
  // (settle: the clamped rate f * omega removes 0.4 rad in < 0.2 s), the error stays small.
  const double settle_s = 0.25;
  const double relocked = change + new_period + settle_s;
  const double rms = rms_between(tr, relocked, gait.end_s());
  const double worst = max_between(tr.err, tr, relocked, gait.end_s());
  const double omega_err = max_between(tr.omega_rel_err, tr, relocked, gait.end_s());
  ::testing::Test::RecordProperty("rms_rad", std::to_string(rms));
  ::testing::Test::RecordProperty("max_rad", std::to_string(worst));
  ::testing::Test::RecordProperty("omega_rel_err", std::to_string(omega_err));
  EXPECT_LT(rms, 0.1) << "period 1.0 -> " << new_period;
  EXPECT_LT(worst, 0.15) << "period 1.0 -> " << new_period;
  EXPECT_LT(omega_err, 0.05) << "period 1.0 -> " << new_period;
  // Locked before the change, and the change was visible (else the test would be trivial).
  EXPECT_LT(rms_between(tr, nth_strike(gait, 3), change), 0.1);
  EXPECT_GT(max_between(tr.err, tr, change, relocked), 0.2);
}

TEST(PhaseEstimator, RelocksWithinTwoStepsAfterCadenceRisesTwentyPercent) {
  expect_relock(1.0 / 1.2);
}

TEST(PhaseEstimator, RelocksWithinTwoStepsAfterCadenceFallsTwentyPercent) {
  expect_relock(1.0 / 0.8);
}

// Walks whose strides are overdue by more than the miss tolerance (35 %) for the estimator's
// omega: each foot's first such stride is declared missed, but the other foot struck once in
// between, so it was one long stride and omega takes it. Before this rule the estimator stayed
// `lost` for good (every stride overdue, so none was measured): seen in the process tests when
// a start-up transient left omega too high, and it would have hit any pilot walking more than
// 35 % slower than the nominal period.
void expect_relock_after_overdue_strides(const std::vector<double>& strides, double from_s) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.002;
  const SyntheticGait gait(strides, opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  const std::uint32_t misses = tr.out.back().counters.missed_heel_strikes;
  ::testing::Test::RecordProperty("missed_heel_strikes", std::to_string(misses));
  EXPECT_GE(misses, 1u) << "no stride was overdue: the test would be trivial";
  EXPECT_LE(misses, 2u) << "more than one false miss per foot";
  const double end = gait.end_s() - 0.01;
  EXPECT_LT(max_between(tr.omega_rel_err, tr, from_s, end), 0.05);
  EXPECT_LT(rms_between(tr, from_s, gait.end_s()), 0.1);
  bool walking = true;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.t[k] >= from_s && tr.t[k] < end)
      walking = walking && tr.out[k].state == GaitState::kWalking;
  }
  EXPECT_TRUE(walking) << "still lost after the overdue strides";
}

TEST(PhaseEstimator, LocksOnToAPilotMuchSlowerThanTheNominalPeriod) {
  // Nominal 1.2 s, the pilot's strides 1.8 s: overdue by 50 % from the first stride.
  const std::vector<double> strides(12, 1.8);
  expect_relock_after_overdue_strides(strides, 1.0 + 3.0 * 1.8 + 0.25);
}

TEST(PhaseEstimator, RelocksAfterASlowDownBeyondTheMissTolerance) {
  std::vector<double> strides(8, 1.0);
  strides.insert(strides.end(), 10, 1.9);  // 90 % longer strides from the 9th on
  const double change = 1.0 + 8.0;
  expect_relock_after_overdue_strides(strides, change + 2.0 * 1.9 + 0.25);
}

TEST(PhaseEstimator, MissingHeelStrikeFreeRunsAndIsReported) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.002;
  opt.missing_left = {6};
  const SyntheticGait gait(std::vector<double>(12, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  const double missed = gait.left_strikes()[6];
  // Reported once, about (1 + tolerance) strides after the previous left strike.
  EXPECT_EQ(tr.out.back().counters.missed_heel_strikes, 1u);
  bool saw_lost = false;
  double reported_at = -1.0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.out[k].missed_mask != 0) {
      reported_at = tr.t[k];
      EXPECT_EQ(tr.out[k].missed_mask, 0b10);
    }
    saw_lost = saw_lost || tr.out[k].state == GaitState::kLost;
  }
  EXPECT_TRUE(saw_lost);
  EXPECT_NEAR(reported_at, missed + est.config().miss_tolerance, 0.01);
  // Back to walking at the next left strike, and the phase was never derailed.
  EXPECT_EQ(tr.out.back().state, GaitState::kWalking);
  EXPECT_LT(max_between(tr.err, tr, missed - 1.0, gait.end_s()), 0.1);
  EXPECT_LT(rms_between(tr, missed - 1.0, gait.end_s()), 0.05);
  // The stride that spans the miss is not a frequency measurement.
  EXPECT_LT(max_between(tr.omega_rel_err, tr, missed, gait.end_s()), 0.02);
}

TEST(PhaseEstimator, ChatteringHeelSwitchGivesExactlyOneHeelStrike) {
  SyntheticGait::Options opt;
  opt.chatter_s = 0.010;
  const SyntheticGait gait(std::vector<double>(6, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s() + 0.1);
  int strikes = 0;
  for (const GaitOutput& o : tr.out) {
    strikes += (o.heel_strike_mask & 1) + ((o.heel_strike_mask >> 1) & 1);
  }
  const int truth = static_cast<int>(gait.left_strikes().size() + gait.right_strikes().size());
  EXPECT_EQ(strikes, truth);
  EXPECT_EQ(tr.out.back().step_count, static_cast<std::uint32_t>(truth));
  EXPECT_GT(tr.out.back().counters.chatter_events, static_cast<std::uint32_t>(truth));
  EXPECT_EQ(tr.out.back().counters.rejected_periods, 0u);
  EXPECT_LT(rms_between(tr, nth_strike(gait, 3), gait.end_s()), 0.1);
}

TEST(PhaseEstimator, HeelBounceIsRejectedAsImplausiblePeriod) {
  SyntheticGait::Options opt;
  opt.bounce_left = {3, 5};
  const SyntheticGait gait(std::vector<double>(8, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s() + 0.1);
  const int truth = static_cast<int>(gait.left_strikes().size() + gait.right_strikes().size());
  EXPECT_EQ(tr.out.back().step_count, static_cast<std::uint32_t>(truth));
  EXPECT_EQ(tr.out.back().counters.rejected_periods, 2u);
  EXPECT_LT(rms_between(tr, nth_strike(gait, 3), gait.end_s()), 0.1);
}

TEST(PhaseEstimator, TooLongStrideIsNotUsedForFrequency) {
  PhaseEstimatorConfig c = test_config();
  c.nominal_period_s = 1.0;
  c.max_period_s = 1.3;
  // One left stride of 1.32 s (not overdue by the miss tolerance, but above max_period_s).
  std::vector<double> strides(10, 1.0);
  strides[5] = 1.32;
  const SyntheticGait gait(strides, {});
  PhaseEstimator est(c);
  const Trace tr = run(gait, est, gait.end_s());
  EXPECT_EQ(tr.out.back().counters.missed_heel_strikes, 0u);
  EXPECT_EQ(tr.out.back().counters.rejected_periods, 1u);
}

TEST(PhaseEstimator, StartsWalkingOnlyAfterStartStepsAndDetectsStandingAfterTimeout) {
  const SyntheticGait gait(std::vector<double>(6, 1.0), {});
  PhaseEstimator est(test_config());
  const double first = nth_strike(gait, 1);
  const double second = nth_strike(gait, 2);
  const double last = gait.end_s();
  const double timeout = est.config().stop_timeout_s;
  const Trace tr = run(gait, est, last + timeout + 2.0);
  // A strike is recognised one debounce time after its switch edge.
  const double debounce = est.config().debounce_s;
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    const double t = tr.t[k];
    const GaitState s = tr.out[k].state;
    if (t < second + debounce - 0.0005) {
      EXPECT_EQ(s, GaitState::kStanding) << "t=" << t;
      if (t > first + debounce + 0.0005) {
        EXPECT_GT(tr.out[k].step_count, 0u);
      }
    } else if (t > second + debounce + 0.0005 && t < last + timeout - 0.002) {
      EXPECT_EQ(s, GaitState::kWalking) << "t=" << t;
    } else if (t > last + timeout + 0.002) {
      EXPECT_EQ(s, GaitState::kStanding) << "t=" << t;
    }
  }
  const GaitOutput& end = tr.out.back();
  EXPECT_EQ(end.counters.missed_heel_strikes, 0u);  // standing still is not a miss
  EXPECT_LT(end.amplitude.maxCoeff(), 0.01);        // r -> 0 by Eq. 19
  // Phase at rest; the published rate decays with it, the Eq. 15 estimate is kept.
  EXPECT_LT(end.phase_rate_rad_s.maxCoeff(), 0.01 * end.omega_estimate_rad_s);
  EXPECT_LT(end.omega_rad_s, 0.01 * end.omega_estimate_rad_s);
  EXPECT_NEAR(end.omega_estimate_rad_s, kTwoPi, 0.05);
  // While walking the amplitude rose towards r0 = 1.
  const std::size_t at_last = static_cast<std::size_t>(last * 1000.0);
  EXPECT_GT(tr.out[at_last].amplitude.minCoeff(), 0.95);
}

TEST(PhaseEstimator, AmplitudeFollowsEq19) {
  PhaseEstimatorConfig c = test_config();
  c.start_steps = 1;
  const SyntheticGait gait(std::vector<double>(8, 1.0), {});
  PhaseEstimator est(c);
  const Trace tr = run(gait, est, 4.0);
  // From the first heel strike (recognised one debounce time after the switch edge) r rises as
  // r0 (1 - exp(-mu t / tau)).
  const double t0 = nth_strike(gait, 1) + c.debounce_s;
  for (double dt : {0.1, 0.25, 0.5, 1.0}) {
    const std::size_t k = static_cast<std::size_t>(std::llround((t0 + dt) * 1000.0));
    const double expected = 1.0 - std::exp(-c.amplitude_mu * (tr.t[k] - t0) / c.amplitude_tau_s);
    EXPECT_NEAR(tr.out[k].amplitude(0), expected, 0.01) << "dt=" << dt;
  }
}

TEST(PhaseEstimator, PhaseIsContinuousAndMonotoneAtResets) {
  SyntheticGait::Options opt;
  opt.jitter_s = 0.01;
  std::vector<double> strides(6, 1.0);
  strides.insert(strides.end(), 6, 0.8);
  const SyntheticGait gait(strides, opt);
  const PhaseEstimatorConfig c = test_config();
  PhaseEstimator est(c);
  const Trace tr = run(gait, est, gait.end_s());
  double worst_excess = 0.0;
  double worst_rate_step = 0.0;
  const double walking_from = nth_strike(gait, 3);  // the restart from rest is a rate step
  for (std::size_t k = 1; k < tr.out.size(); ++k) {
    const double dt = tr.t[k] - tr.t[k - 1];
    const double omega = tr.out[k - 1].omega_estimate_rad_s;
    for (Eigen::Index i = 0; i < 4; ++i) {
      const double step = wrap_error(tr.out[k].phase_rad(i) - tr.out[k - 1].phase_rad(i));
      ASSERT_GE(step, 0.0) << "phase ran backwards at t=" << tr.t[k];
      // Free rate plus the clamp of the correction plus the largest coupling term (3 kappa).
      const double bound = ((1.0 + c.reset_max_rate_fraction) * omega + 3.0 * c.kappa) * dt;
      worst_excess = std::max(worst_excess, step - bound);
      if (tr.t[k] < walking_from) continue;
      worst_rate_step = std::max(worst_rate_step, std::abs(tr.out[k].phase_rate_rad_s(i) -
                                                           tr.out[k - 1].phase_rate_rad_s(i)));
    }
  }
  EXPECT_LE(worst_excess, 1e-9);
  // A hard reset would move the phase by up to ~0.5 rad in one frame; the rate is also smooth
  // (except when Eq. 15 changes omega, which is a step of |delta omega| <= 2 rad/s here).
  ::testing::Test::RecordProperty("worst_rate_step", std::to_string(worst_rate_step));
  EXPECT_LT(worst_rate_step, 2.5);
}

TEST(PhaseEstimator, LegsStayInAntiPhaseAndHipsAtZeroAtOwnHeelStrike) {
  SyntheticGait::Options opt;
  const SyntheticGait gait(std::vector<double>(10, 1.0), opt);
  PhaseEstimator est(test_config());
  const Trace tr = run(gait, est, gait.end_s());
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    if (tr.t[k] < nth_strike(gait, 4)) continue;
    const JointVector& p = tr.out[k].phase_rad;
    EXPECT_NEAR(std::abs(wrap_error(p(0) - p(2))), kPi, 1e-3);
    EXPECT_NEAR(wrap_error(p(1) - p(0)), 0.0, 1e-3);
    EXPECT_NEAR(wrap_error(p(3) - p(2)), 0.0, 1e-3);
  }
  // At a right heel strike (switch edge + debounce) the right hip is near 0 + omega*debounce.
  const double t_right = gait.right_strikes()[6];
  const std::size_t k = static_cast<std::size_t>(std::llround(t_right * 1000.0));
  EXPECT_NEAR(wrap_error(tr.out[k].phase_rad(0)), 0.0, 0.05);
  EXPECT_NEAR(std::abs(wrap_error(tr.out[k].phase_rad(2))), kPi, 0.05);
}

TEST(PhaseEstimator, IgnoresFramesWhoseStampDoesNotIncrease) {
  PhaseEstimator est(test_config());
  GaitInput in;
  in.stamp_ns = kStartNs;
  est.update(in);
  in.stamp_ns = kStartNs + kMs;
  const JointVector before = est.update(in).phase_rad;
  in.stamp_ns = kStartNs + kMs;  // repeated
  EXPECT_EQ(est.update(in).phase_rad, before);
  in.stamp_ns = kStartNs;  // backwards
  EXPECT_EQ(est.update(in).counters.bad_stamps, 2u);
}

TEST(PhaseEstimator, IntegratesActualTimeBetweenStamps) {
  PhaseEstimatorConfig c = test_config();
  c.start_steps = 1;
  const SyntheticGait gait(std::vector<double>(10, 1.0), {});
  // Same walk sampled at 1 kHz and at an irregular 1-7 ms: the phases agree.
  PhaseEstimator a(c);
  PhaseEstimator b(c);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> step_ms(1, 7);
  double tb = 0.0;
  double worst = 0.0;
  for (double t = 0.0; t < 8.0; t += 0.001) {
    const GaitOutput& oa = a.update(gait.sample(t));
    if (t + 1e-9 >= tb) {
      const GaitOutput& ob = b.update(gait.sample(t));
      if (t > 3.0) {
        for (Eigen::Index i = 0; i < 4; ++i) {
          worst = std::max(worst, std::abs(wrap_error(oa.phase_rad(i) - ob.phase_rad(i))));
        }
      }
      tb += 0.001 * step_ms(rng);
    }
  }
  EXPECT_LT(worst, 0.05);
}

TEST(PhaseEstimator, UpdateAllocatesNothing) {
  SyntheticGait::Options opt;
  opt.chatter_s = 0.01;
  opt.missing_left = {4};
  const SyntheticGait gait(std::vector<double>(8, 1.0), opt);
  std::vector<GaitInput> inputs;
  for (double t = 0.0; t < gait.end_s() + 3.0; t += 0.001) inputs.push_back(gait.sample(t));
  PhaseEstimator est(test_config());
  exo::test::AllocScope scope;
  std::uint32_t steps = 0;
  for (const GaitInput& in : inputs) steps = est.update(in).step_count;
  const std::size_t allocations = scope.stop();
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(steps, 10u);  // the run exercised strikes, a miss and the stop
}

TEST(PhaseEstimatorConfig, ReadsKeysAndKeepsDefaults) {
  auto doc = config::Document::from_string(
      "coupling: {kappa: 2.0}\n"
      "frequency: {nominal_period_s: 1.0, gain: 0.5}\n"
      "amplitude: {r0: [1.0, 0.8, 1.0, 0.8]}\n",
      "gait.yaml");
  const PhaseEstimatorConfig c = PhaseEstimatorConfig::from_config(doc.root());
  doc.finish();
  EXPECT_DOUBLE_EQ(c.kappa, 2.0);
  EXPECT_DOUBLE_EQ(c.nominal_period_s, 1.0);
  EXPECT_DOUBLE_EQ(c.frequency_gain, 0.5);
  EXPECT_DOUBLE_EQ(c.amplitude_r0(1), 0.8);
  EXPECT_DOUBLE_EQ(c.debounce_s, PhaseEstimatorConfig{}.debounce_s);
}

TEST(PhaseEstimatorConfig, RejectsInconsistentSettingsNamingTheKey) {
  const auto load = [](const std::string& text) {
    auto doc = config::Document::from_string(text, "gait.yaml");
    return PhaseEstimatorConfig::from_config(doc.root());
  };
  try {
    load("frequency: {min_period_s: 1.5, max_period_s: 1.0}\n");
    FAIL() << "expected ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.key_path(), "frequency.max_period_s");
  }
  try {
    load("frequency: {min_period_s: 0.2, nominal_period_s: 0.5}\ncontacts: {debounce_s: 0.1}\n");
    FAIL() << "expected ConfigError";
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.key_path(), "contacts.debounce_s");
  }
  EXPECT_THROW(load("reset: {max_rate_fraction: 1.0}\n"), config::ConfigError);
  EXPECT_THROW(load("amplitude: {r0: [1, 1, 1]}\n"), config::ConfigError);
  PhaseEstimatorConfig bad;
  bad.frequency_gain = 0.0;
  EXPECT_THROW(PhaseEstimator{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace exo::gait
