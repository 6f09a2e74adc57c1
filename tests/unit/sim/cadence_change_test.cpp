// Cadence changes during a run (SimConfig::cadence_changes, GaitGenerator::set_cadence_factor)
// and the missed heel strike of fault injection (Simulator::miss_next_heel_strike).

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "sim/simulator.hpp"
#include "sim_test_support.hpp"

namespace exo::sim {
namespace {

using testing::shipped_config;

// Times of the true heel strikes of one leg over `duration_s`, stepping at 1 kHz.
struct Strikes {
  std::vector<double> right, left;
};

template <typename Each>
Strikes run(Simulator& s, double duration_s, Each each) {
  Strikes out;
  std::array<std::uint64_t, kLegs> seen = s.truth().heel_strikes;
  const int frames = static_cast<int>(duration_s * 1000.0);
  for (int k = 0; k < frames; ++k) {
    s.step(0.001);
    each(s);
    const GroundTruth& g = s.truth();
    if (g.heel_strikes[0] != seen[0]) out.right.push_back(g.time_s);
    if (g.heel_strikes[1] != seen[1]) out.left.push_back(g.time_s);
    seen = g.heel_strikes;
  }
  return out;
}

TEST(CadenceChange, PeriodsShortenByTheFactorFromTheFirstHeelStrikeAfterTheTime) {
  SimConfig c = shipped_config();
  c.profile.period_std_frac = 0.0;  // a clean period to compare with
  c.cadence_changes = {{5.0, 1.2}, {12.0, 0.8}};
  Simulator s(c);
  double period_at_5 = 0.0;
  const Strikes st = run(s, 20.0, [&](const Simulator& sim) {
    if (period_at_5 == 0.0 && sim.time_s() >= 5.0) period_at_5 = sim.gait().period_s();
  });
  // The step in progress at 5 s keeps its period; the change waits for the next heel strike.
  EXPECT_DOUBLE_EQ(period_at_5, c.profile.period_s);
  const auto stride_after = [&](const std::vector<double>& v, double t) {
    for (std::size_t i = 0; i + 1 < v.size(); ++i) {
      if (v[i] >= t) return v[i + 1] - v[i];
    }
    return 0.0;
  };
  const double base = c.profile.period_s;
  EXPECT_NEAR(stride_after(st.right, 0.5), base, 2e-3);
  EXPECT_NEAR(stride_after(st.right, 5.6), base / 1.2, 2e-3);
  EXPECT_NEAR(stride_after(st.left, 5.6), base / 1.2, 2e-3);
  EXPECT_NEAR(stride_after(st.right, 12.6), base / 0.8, 2e-3);  // relative to the profile
  EXPECT_DOUBLE_EQ(s.gait().cadence_factor(), 0.8);
  // The first heel strike at or after 5 s already starts a short step.
  double first_after = 0.0, next = 0.0;
  std::vector<double> all = st.right;
  all.insert(all.end(), st.left.begin(), st.left.end());
  std::sort(all.begin(), all.end());
  for (std::size_t i = 0; i + 1 < all.size(); ++i) {
    if (all[i] >= 5.0) {
      first_after = all[i];
      next = all[i + 1];
      break;
    }
  }
  EXPECT_NEAR(next - first_after, 0.5 * base / 1.2, 2e-3);
  // reset() goes back to the profile's cadence and replays the schedule.
  s.reset();
  EXPECT_DOUBLE_EQ(s.gait().cadence_factor(), 1.0);
  EXPECT_DOUBLE_EQ(s.gait().period_s(), base);
}

TEST(CadenceChange, GaitPhaseAndIntendedMotionStayContinuousAcrossTheChange) {
  SimConfig c = shipped_config();
  c.cadence_changes = {{3.0, 1.2}};
  Simulator s(c);
  double prev_phase = s.truth().gait_phase_rad[0];
  double prev_q = s.truth().pilot_intended_q_rad(1);
  double max_phase_step = 0.0, max_q_step = 0.0;
  (void)run(s, 6.0, [&](const Simulator& sim) {
    double d = sim.truth().gait_phase_rad[0] - prev_phase;
    if (d < -M_PI) d += 2.0 * M_PI;
    max_phase_step = std::max(max_phase_step, d);
    max_q_step = std::max(max_q_step, std::abs(sim.truth().pilot_intended_q_rad(1) - prev_q));
    prev_phase = sim.truth().gait_phase_rad[0];
    prev_q = sim.truth().pilot_intended_q_rad(1);
  });
  // 1 ms at 1.2 x the natural cadence (+3 sigma of variability) is about 7.3 mrad of phase.
  EXPECT_LT(max_phase_step, 2.0 * M_PI * 0.001 * 1.2 * 1.07 / c.profile.period_s);
  EXPECT_LT(max_q_step, 0.02);  // the knee moves at most about 7 rad/s
}

TEST(CadenceChange, ConfigListIsReadSortedAndBadEntriesNameTheKey) {
  auto doc = config::Document::from_string(
      "cadence_changes: [{at_s: 20, factor: 0.9}, {at_s: 10, factor: 1.2}]\n", "x.yaml");
  const std::vector<CadenceChange> v =
      CadenceChange::list_from_config(doc.root(), "cadence_changes");
  doc.finish();
  ASSERT_EQ(v.size(), 2u);
  EXPECT_DOUBLE_EQ(v[0].at_s, 10.0);
  EXPECT_DOUBLE_EQ(v[0].factor, 1.2);
  EXPECT_DOUBLE_EQ(v[1].at_s, 20.0);
  auto none = config::Document::from_string("other: 1\n", "x.yaml");
  EXPECT_TRUE(CadenceChange::list_from_config(none.root(), "cadence_changes").empty());
  for (const char* bad :
       {"cadence_changes: [{at_s: 1, factor: 5}]\n", "cadence_changes: [{at_s: -1, factor: 1.1}]\n",
        "cadence_changes: [{factor: 1.1}]\n"}) {
    auto d = config::Document::from_string(bad, "x.yaml");
    try {
      (void)CadenceChange::list_from_config(d.root(), "cadence_changes");
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("cadence_changes"), std::string::npos) << e.what();
    }
  }
  SimConfig c = shipped_config();
  c.cadence_changes = {{1.0, 0.1}};
  EXPECT_THROW(c.validate(), std::invalid_argument);
  c.cadence_changes = {{5.0, 1.1}, {1.0, 1.1}};
  EXPECT_THROW(c.validate(), std::invalid_argument);
}

TEST(MissedHeelStrike, HeelSwitchStaysOpenForOneStanceOfThatLegOnly) {
  SimConfig c = shipped_config();
  c.sensors.switch_chatter_s = 0.0;  // clean edges to count
  c.profile.period_std_frac = 0.0;   // heel strikes every 0.55 s: R 2.2, L 2.75, R 3.3 s
  Simulator s(c);
  (void)run(s, 2.0, [](const Simulator&) {});
  s.miss_next_heel_strike(Leg::kLeft);
  std::array<int, kLegs> sensor_closings{}, true_strikes{};
  std::array<bool, kLegs> prev{s.sensors().heel_contact[0], s.sensors().heel_contact[1]};
  std::array<std::uint64_t, kLegs> seen = s.truth().heel_strikes;
  bool toe_closed_while_masked = false;
  (void)run(s, 1.1 * c.profile.period_s, [&](const Simulator& sim) {
    for (std::size_t l = 0; l < kLegs; ++l) {
      const bool now = sim.sensors().heel_contact[l];
      if (now && !prev[l]) ++sensor_closings[l];
      prev[l] = now;
      if (sim.truth().heel_strikes[l] != seen[l]) ++true_strikes[l];
    }
    seen = sim.truth().heel_strikes;
    if (sim.truth().heel_contact[1] && !sim.sensors().heel_contact[1] &&
        sim.sensors().toe_contact[1]) {
      toe_closed_while_masked = true;
    }
  });
  EXPECT_EQ(true_strikes[0], 1);
  EXPECT_EQ(true_strikes[1], 1);
  EXPECT_EQ(sensor_closings[0], 1) << "the right heel switch must work";
  EXPECT_EQ(sensor_closings[1], 0) << "the left heel strike must be hidden";
  EXPECT_TRUE(toe_closed_while_masked) << "the toe switch keeps working";
  EXPECT_EQ(s.hidden_heel_strikes(Leg::kLeft), 1u);
  EXPECT_EQ(s.hidden_heel_strikes(Leg::kRight), 0u);
  // Once only: the next stride closes the switch again.
  sensor_closings = {};
  (void)run(s, c.profile.period_s, [&](const Simulator& sim) {
    for (std::size_t l = 0; l < kLegs; ++l) {
      const bool now = sim.sensors().heel_contact[l];
      if (now && !prev[l]) ++sensor_closings[l];
      prev[l] = now;
    }
  });
  EXPECT_EQ(sensor_closings[1], 1);
  EXPECT_EQ(s.hidden_heel_strikes(Leg::kLeft), 1u);
}

}  // namespace
}  // namespace exo::sim
