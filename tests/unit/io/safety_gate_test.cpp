// The last safety authority before the drives: freshness of commands, NaN, clamp, soft joint
// limits, the safe state and re-arming.

#include "io/safety_gate.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "alloc_counter.hpp"

namespace exo::io {
namespace {

SafetyConfig base() {
  SafetyConfig c;
  c.torque_limit_nm = JointVector::Constant(40.0);
  c.q_min_rad = JointVector::Constant(-1.0);
  c.q_max_rad = JointVector::Constant(1.0);
  c.rearm_good_commands = 3;
  c.command_timeout_cycles = 2;
  return c;
}

GateCommand cmd(std::uint64_t seq, double torque) {
  GateCommand c;
  c.seq = seq;
  c.torque_nm = JointVector::Constant(torque);
  return c;
}

const JointVector kZero = JointVector::Zero();

// Arms the gate with fresh commands for cycles 1..n; returns the next cycle number.
std::uint64_t arm(SafetyGate& g, int n) {
  std::uint64_t cycle = 1;
  for (int i = 0; i < n; ++i, ++cycle) {
    GateCommand c = cmd(cycle - 1, 5.0);
    (void)g.apply(cycle, &c, kZero, kZero);
  }
  return cycle;
}

TEST(SafetyGate, StartsSafeAndGivesZeroTorqueWithoutCommands) {
  SafetyGate g(base());
  EXPECT_TRUE(g.safe());
  EXPECT_EQ(g.reason(), SafeReason::kStartup);
  EXPECT_TRUE(g.apply(1, nullptr, kZero, kZero).isZero());
}

TEST(SafetyGate, ReArmsAfterConfiguredGoodCommands) {
  SafetyGate g(base());
  GateCommand c = cmd(0, 5.0);
  EXPECT_TRUE(g.apply(1, &c, kZero, kZero).isZero());
  c.seq = 1;
  EXPECT_TRUE(g.apply(2, &c, kZero, kZero).isZero());
  c.seq = 2;
  EXPECT_DOUBLE_EQ(g.apply(3, &c, kZero, kZero)[0], 5.0);  // the third good one re-arms
  EXPECT_FALSE(g.safe());
  EXPECT_EQ(g.counters().rearms, 1u);
}

TEST(SafetyGate, LateCommandIsUsedAndCountedStaleOneIsSafe) {
  SafetyGate g(base());
  std::uint64_t cycle = arm(g, 3);
  GateCommand late = cmd(cycle - 2, 7.0);  // one cycle late
  EXPECT_DOUBLE_EQ(g.apply(cycle, &late, kZero, kZero)[1], 7.0);
  EXPECT_EQ(g.counters().late, 1u);
  ++cycle;
  GateCommand stale = cmd(cycle - 3, 7.0);  // two cycles late: older than the timeout
  EXPECT_TRUE(g.apply(cycle, &stale, kZero, kZero).isZero());
  EXPECT_TRUE(g.safe());
  EXPECT_EQ(g.reason(), SafeReason::kStale);
  EXPECT_EQ(g.counters().safe_entries, 1u);
}

TEST(SafetyGate, StrictTimeoutMakesAnyLateCommandStale) {
  SafetyConfig c = base();
  c.command_timeout_cycles = 1;
  SafetyGate g(c);
  std::uint64_t cycle = arm(g, 3);
  GateCommand late = cmd(cycle - 2, 7.0);
  EXPECT_TRUE(g.apply(cycle, &late, kZero, kZero).isZero());
  EXPECT_TRUE(g.safe());
}

TEST(SafetyGate, NonFiniteTorqueGivesSafeStateAtOnce) {
  SafetyGate g(base());
  std::uint64_t cycle = arm(g, 3);
  GateCommand bad = cmd(cycle - 1, 5.0);
  bad.torque_nm[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(g.apply(cycle, &bad, kZero, kZero).isZero());
  EXPECT_EQ(g.reason(), SafeReason::kNonFinite);
  EXPECT_EQ(g.counters().non_finite, 1u);
  ++cycle;
  GateCommand inf = cmd(cycle - 1, std::numeric_limits<double>::infinity());
  EXPECT_TRUE(g.apply(cycle, &inf, kZero, kZero).allFinite());
  EXPECT_TRUE(g.apply(cycle, &inf, kZero, kZero).isZero());
}

TEST(SafetyGate, ClampsTorqueToTheLimit) {
  SafetyGate g(base());
  std::uint64_t cycle = arm(g, 3);
  GateCommand big = cmd(cycle - 1, 100.0);
  big.torque_nm[1] = -250.0;
  const JointVector t = g.apply(cycle, &big, kZero, kZero);
  EXPECT_DOUBLE_EQ(t[0], 40.0);
  EXPECT_DOUBLE_EQ(t[1], -40.0);
  EXPECT_EQ(g.counters().clamped, 4u);
}

TEST(SafetyGate, NoTorqueDrivesFurtherPastASoftLimit) {
  SafetyGate g(base());
  std::uint64_t cycle = arm(g, 3);
  JointVector q = JointVector::Zero();
  q[0] = 1.2;   // past the upper limit
  q[1] = -1.5;  // past the lower limit
  GateCommand c;
  c.seq = cycle - 1;
  c.torque_nm << 10.0, -10.0, 10.0, -10.0;
  JointVector t = g.apply(cycle, &c, q, kZero);
  EXPECT_DOUBLE_EQ(t[0], 0.0);   // would push further up
  EXPECT_DOUBLE_EQ(t[1], 0.0);   // would push further down
  EXPECT_DOUBLE_EQ(t[2], 10.0);  // inside the range: passes
  ++cycle;
  c.seq = cycle - 1;
  c.torque_nm << -10.0, 10.0, 0.0, 0.0;  // back towards the range: allowed
  t = g.apply(cycle, &c, q, kZero);
  EXPECT_DOUBLE_EQ(t[0], -10.0);
  EXPECT_DOUBLE_EQ(t[1], 10.0);
  EXPECT_EQ(g.counters().limit_blocked, 2u);
}

TEST(SafetyGate, DampingSafeStateOpposesVelocityWithinLimits) {
  SafetyConfig c = base();
  c.safe_state = SafeStateKind::kDamping;
  c.damping_nm_s_per_rad = JointVector::Constant(10.0);
  SafetyGate g(c);
  JointVector qd;
  qd << 1.0, -2.0, 10.0, std::numeric_limits<double>::quiet_NaN();
  const JointVector t = g.apply(1, nullptr, kZero, qd);
  EXPECT_DOUBLE_EQ(t[0], -10.0);
  EXPECT_DOUBLE_EQ(t[1], 20.0);
  EXPECT_DOUBLE_EQ(t[2], -40.0);  // -100 clamped
  EXPECT_DOUBLE_EQ(t[3], 0.0);    // a broken velocity gives no torque
}

TEST(SafetyGate, ExplicitPolicyWaitsForTheRequest) {
  SafetyConfig c = base();
  c.rearm = RearmPolicy::kExplicit;
  SafetyGate g(c);
  std::uint64_t cycle = arm(g, 10);
  EXPECT_TRUE(g.safe()) << "re-armed without a request";
  g.request_rearm();
  GateCommand ok = cmd(cycle - 1, 3.0);
  EXPECT_DOUBLE_EQ(g.apply(cycle, &ok, kZero, kZero)[0], 3.0);
  EXPECT_FALSE(g.safe());
}

TEST(SafetyGate, ExplicitAtStartWaitsForTheRequestOnceThenReArmsByItself) {
  SafetyConfig c = base();
  c.rearm = RearmPolicy::kExplicitAtStart;
  SafetyGate g(c);
  std::uint64_t cycle = arm(g, 10);
  EXPECT_TRUE(g.safe()) << "armed after a start without the operator's request";
  EXPECT_EQ(g.reason(), SafeReason::kStartup);
  g.request_rearm();
  GateCommand ok = cmd(cycle - 1, 3.0);
  EXPECT_DOUBLE_EQ(g.apply(cycle++, &ok, kZero, kZero)[0], 3.0);
  EXPECT_FALSE(g.safe());
  // A stale command later: safe, and back after rearm_good_commands (3) good ones, no request.
  EXPECT_TRUE(g.apply(cycle++, nullptr, kZero, kZero).isZero());
  EXPECT_TRUE(g.safe());
  EXPECT_EQ(g.reason(), SafeReason::kStale);
  for (int i = 0; i < 2; ++i) {
    ok.seq = cycle - 1;
    EXPECT_TRUE(g.apply(cycle++, &ok, kZero, kZero).isZero()) << "re-armed after " << i + 1;
  }
  ok.seq = cycle - 1;
  EXPECT_DOUBLE_EQ(g.apply(cycle++, &ok, kZero, kZero)[0], 3.0);
  EXPECT_EQ(g.counters().rearms, 2u);
}

TEST(SafetyGate, EnterSafeFromTheServiceHolds) {
  SafetyGate g(base());
  std::uint64_t cycle = arm(g, 3);
  g.enter_safe(SafeReason::kRequested);
  GateCommand ok = cmd(cycle - 1, 3.0);
  EXPECT_TRUE(g.apply(cycle, &ok, kZero, kZero).isZero());
  EXPECT_EQ(g.reason(), SafeReason::kRequested);
}

TEST(SafetyGate, ApplyAllocatesNothing) {
  SafetyGate g(base());
  test::AllocScope scope;
  for (std::uint64_t cycle = 1; cycle < 5000; ++cycle) {
    GateCommand c = cmd(cycle % 7 == 0 ? 0 : cycle - 1, cycle % 11 == 0 ? 100.0 : 1.0);
    (void)g.apply(cycle, &c, kZero, kZero);
  }
  EXPECT_EQ(scope.stop(), 0u);
}

TEST(SafetyConfig, RefusesLimitAboveTheDriveRating) {
  auto doc = config::Document::from_string("torque_limit_nm: [40, 40, 90, 40]\n", "s.yaml");
  try {
    (void)SafetyConfig::from_config(doc.root(), JointVector::Constant(60.0));
    FAIL();
  } catch (const config::ConfigError& e) {
    EXPECT_EQ(e.key_path(), "torque_limit_nm[2]");
  }
  auto doc2 = config::Document::from_string("q_min_rad: [0, 0, 0, 0]\nq_max_rad: [1, -1, 1, 1]\n",
                                            "s.yaml");
  EXPECT_THROW((void)SafetyConfig::from_config(doc2.root(), JointVector::Constant(60.0)),
               config::ConfigError);
}

}  // namespace
}  // namespace exo::io
