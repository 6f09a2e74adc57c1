#include "io/safety_gate.hpp"

#include <cmath>

namespace exo::io {

const char* to_string(SafeReason r) noexcept {
  switch (r) {
    case SafeReason::kNone:
      return "none";
    case SafeReason::kStartup:
      return "startup";
    case SafeReason::kStale:
      return "stale_command";
    case SafeReason::kNonFinite:
      return "non_finite_command";
    case SafeReason::kRequested:
      return "requested";
  }
  return "?";
}

namespace {
JointVector joint_list(const config::Node& n, const char* key, const JointVector& fallback) {
  if (!n.has(key)) return fallback;
  const std::vector<double> v = n.get_list<double>(key, kJoints, kJoints);
  JointVector out;
  for (std::size_t j = 0; j < kJoints; ++j) out[static_cast<int>(j)] = v[j];
  return out;
}
}  // namespace

SafetyConfig SafetyConfig::from_config(const config::Node& n, const JointVector& hard_limit) {
  SafetyConfig c;
  c.torque_limit_nm = joint_list(n, "torque_limit_nm", c.torque_limit_nm.cwiseMin(hard_limit));
  for (std::size_t j = 0; j < kJoints; ++j) {
    const int i = static_cast<int>(j);
    const std::string item = "torque_limit_nm[" + std::to_string(j) + "]";
    if (!(c.torque_limit_nm[i] >= 0.0)) n.fail(item, "must be >= 0");
    if (c.torque_limit_nm[i] > hard_limit[i]) {
      n.fail(item, "exceeds the drive's rated torque " + std::to_string(hard_limit[i]) + " N m");
    }
  }
  c.q_min_rad = joint_list(n, "q_min_rad", c.q_min_rad);
  c.q_max_rad = joint_list(n, "q_max_rad", c.q_max_rad);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const int i = static_cast<int>(j);
    if (!(c.q_min_rad[i] < c.q_max_rad[i])) {
      n.fail("q_max_rad[" + std::to_string(j) + "]",
             "must be above q_min_rad[" + std::to_string(j) + "]");
    }
  }
  c.safe_state = n.get_enum_or(
      "safe_state", c.safe_state,
      {{"zero_torque", SafeStateKind::kZeroTorque}, {"damping", SafeStateKind::kDamping}});
  c.damping_nm_s_per_rad = joint_list(n, "damping_nm_s_per_rad", c.damping_nm_s_per_rad);
  for (std::size_t j = 0; j < kJoints; ++j) {
    const double d = c.damping_nm_s_per_rad[static_cast<int>(j)];
    if (!(d >= 0.0 && d <= 50.0)) {
      n.fail("damping_nm_s_per_rad[" + std::to_string(j) + "]", "must be in [0, 50]");
    }
  }
  c.command_timeout_cycles = n.get_or_in("command_timeout_cycles", c.command_timeout_cycles, 1, 10);
  c.rearm = n.get_enum_or("rearm", c.rearm,
                          {{"after_good_commands", RearmPolicy::kAfterGoodCommands},
                           {"explicit", RearmPolicy::kExplicit},
                           {"explicit_at_start", RearmPolicy::kExplicitAtStart}});
  c.rearm_good_commands = n.get_or_in("rearm_good_commands", c.rearm_good_commands, 1, 10000);
  return c;
}

void SafetyGate::enter_safe(SafeReason reason) noexcept {
  if (!safe_) {
    ++counters_.safe_entries;
    reason_ = reason;
  }
  safe_ = true;
  good_streak_ = 0;
}

JointVector SafetyGate::limit(const JointVector& torque, const JointVector& q) noexcept {
  JointVector out = torque;
  for (int j = 0; j < static_cast<int>(kJoints); ++j) {
    const double lim = config_.torque_limit_nm[j];
    if (out[j] > lim) {
      out[j] = lim;
      ++counters_.clamped;
    } else if (out[j] < -lim) {
      out[j] = -lim;
      ++counters_.clamped;
    }
    // At or past a soft limit no torque may push further out.
    if ((q[j] >= config_.q_max_rad[j] && out[j] > 0.0) ||
        (q[j] <= config_.q_min_rad[j] && out[j] < 0.0)) {
      out[j] = 0.0;
      ++counters_.limit_blocked;
    }
  }
  return out;
}

JointVector SafetyGate::safe_torque(const JointVector& q, const JointVector& qd) noexcept {
  if (config_.safe_state == SafeStateKind::kZeroTorque) return JointVector::Zero();
  JointVector tau = -config_.damping_nm_s_per_rad.cwiseProduct(qd);
  // A broken encoder reading must not turn damping into a torque spike.
  for (int j = 0; j < static_cast<int>(kJoints); ++j) {
    if (!std::isfinite(tau[j])) tau[j] = 0.0;
  }
  return limit(tau, q);
}

JointVector SafetyGate::apply(std::uint64_t cycle, const GateCommand* newest, const JointVector& q,
                              const JointVector& qd) noexcept {
  ++counters_.cycles;
  bool usable = false;
  if (newest != nullptr && newest->seq < cycle) {
    const std::uint64_t age = cycle - 1 - newest->seq;  // 0: computed from the previous frame
    if (age < static_cast<std::uint64_t>(config_.command_timeout_cycles)) {
      usable = true;
      if (age == 0) {
        ++counters_.fresh;
      } else {
        ++counters_.late;
      }
    }
  }
  if (!usable) {
    ++counters_.stale;
    enter_safe(SafeReason::kStale);  // keeps the first reason if already safe (e.g. startup)
    return safe_torque(q, qd);
  }
  if (!newest->torque_nm.allFinite()) {
    ++counters_.non_finite;
    enter_safe(SafeReason::kNonFinite);
    return safe_torque(q, qd);
  }
  if (safe_) {
    ++good_streak_;
    // Still kStartup until the first arming (enter_safe keeps the first reason).
    const bool operator_needed =
        config_.rearm == RearmPolicy::kExplicit ||
        (config_.rearm == RearmPolicy::kExplicitAtStart && reason_ == SafeReason::kStartup);
    const bool rearm =
        operator_needed ? rearm_requested_ : good_streak_ >= config_.rearm_good_commands;
    if (!rearm) return safe_torque(q, qd);
    safe_ = false;
    reason_ = SafeReason::kNone;
    rearm_requested_ = false;
    good_streak_ = 0;
    ++counters_.rearms;
  }
  return limit(newest->torque_nm, q);
}

}  // namespace exo::io
