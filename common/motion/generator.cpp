#include "motion/generator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace exo::motion {
namespace {

const MotionConfig& validated(const MotionConfig& config) {
  config.validate();
  return config;
}

const Policy& accepted(const PolicyValidator& validator, const Policy& policy) {
  const PolicyCheck check = validator.check(policy);
  if (!check.ok()) throw std::invalid_argument("initial policy rejected: " + to_string(check));
  return policy;
}

bool all_finite(const JointVector& v) noexcept { return v.allFinite(); }

}  // namespace

TrajectoryGenerator::TrajectoryGenerator(const MotionConfig& config, const Policy& initial)
    : config_(validated(config)),
      validator_(config_),
      switch_(accepted(validator_, initial), config_.switching.after_rollout),
      recorder_(config_.recorder) {
  const VonMisesBasis shape_basis = config_.shape_basis.make();
  const VonMisesBasis gain_basis = config_.gain_basis.make();
  rmps_.reserve(kJoints);
  gain_schedules_.reserve(kJoints);
  for (std::size_t j = 0; j < kJoints; ++j) {
    rmps_.emplace_back(config_.rmp, shape_basis);
    gain_schedules_.emplace_back(config_.gains, gain_basis);
  }
  JointVector goal;
  for (std::size_t j = 0; j < kJoints; ++j) {
    goal(static_cast<Eigen::Index>(j)) = initial.joints[j].goal_rad;
  }
  reset(goal, JointVector::Zero());
}

void TrajectoryGenerator::reset(const JointVector& q_rad, const JointVector& qd_rad_s) noexcept {
  const double kp = config_.gains.kp_min_nm_per_rad;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const Policy& p = switch_.active(leg_of(j));
    rmps_[j].reset(q_rad(i), qd_rad_s(i), p.joints[j].goal_rad);
  }
  // Until the first valid sample the output is a soft hold at the start state.
  last_output_ = DesiredSample{};
  last_output_.q_d_rad = q_rad;
  last_output_.qd_d_rad_s = qd_rad_s;
  last_output_.kp_nm_per_rad.setConstant(kp);
  last_output_.kd_nm_s_per_rad.setConstant(config_.gains.kd_ratio * std::sqrt(kp));
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const Policy& p = switch_.active(static_cast<Leg>(leg));
    last_output_.policy_id[leg] = p.policy_id;
    last_output_.rollout_id[leg] = p.rollout_id;
  }
  recorder_.interrupt();
  has_last_ = false;
}

PolicyCheck TrajectoryGenerator::offer_policy(const Policy& policy) noexcept {
  const PolicyCheck check = validator_.check(policy);
  if (check.ok()) {
    switch_.offer(policy);
    ++counters_.policies_accepted;
    counters_.policies_superseded = switch_.superseded_count();
  } else {
    ++counters_.policies_rejected;
  }
  return check;
}

void TrajectoryGenerator::on_heel_strike(Leg leg, std::int64_t stamp_ns,
                                         std::uint8_t& complete_mask) noexcept {
  const auto l = static_cast<std::size_t>(leg);
  const CycleOutcome outcome = recorder_.end_cycle(leg, stamp_ns, completed_[l]);
  last_outcome_[l] = outcome;
  if (outcome == CycleOutcome::kComplete) {
    ++counters_.cycles_completed;
    counters_.missing_samples += completed_[l].missing_samples;
    complete_mask = static_cast<std::uint8_t>(complete_mask | (1u << l));
  } else if (outcome != CycleOutcome::kNoOpenCycle) {
    ++counters_.cycles_discarded;
  }
  switch (switch_.on_cycle_boundary(leg)) {
    case SwitchEvent::kApplied:
      ++counters_.policies_applied;
      break;
    case SwitchEvent::kReverted:
      ++counters_.rollouts_reverted;
      break;
    case SwitchEvent::kKept:
      break;
  }
  const Policy& active = switch_.active(leg);
  recorder_.begin_cycle(leg, active.policy_id, active.rollout_id, stamp_ns);
}

DesiredSample TrajectoryGenerator::update(const GaitSample& gait,
                                          const MeasuredSample& measured) noexcept {
  if (has_last_ && is_seq_restart(gait.seq, last_seq_)) {
    // Far back: the count restarted (exo_can_io, which numbers the cycles, was restarted).
    // Nothing integrates across it: a fresh start from this sample on.
    ++counters_.seq_restarts;
    recorder_.interrupt();
    has_last_ = false;
  }
  if (has_last_ && gait.seq <= last_seq_) {
    ++counters_.stale_samples;
    DesiredSample out = last_output_;
    out.cycle_complete_mask = 0;
    out.status = UpdateStatus::kStale;
    return out;
  }
  if (!all_finite(gait.phase_rad) || !std::isfinite(gait.omega_rad_s) ||
      !all_finite(gait.amplitude)) {
    // The stamp is not taken over: the next valid sample integrates across this one.
    ++counters_.invalid_inputs;
    recorder_.interrupt();
    DesiredSample out = last_output_;
    out.seq = gait.seq;
    out.source_stamp_ns = gait.source_stamp_ns;
    out.cycle_complete_mask = 0;
    out.status = UpdateStatus::kInvalidInput;
    if (has_last_) last_seq_ = gait.seq;
    return out;
  }

  double dt_s = 0.0;
  if (has_last_) {
    const DtCheck dt =
        check_dt(stamp_dt_s(last_stamp_ns_, gait.source_stamp_ns), config_.rmp.max_dt_s);
    if (dt.status == StepStatus::kNonPositiveDt) ++counters_.dt_nonpositive;
    if (dt.status == StepStatus::kClampedDt) ++counters_.dt_clamped;
    dt_s = dt.dt_s;
  }

  DesiredSample out;
  out.seq = gait.seq;
  out.source_stamp_ns = gait.source_stamp_ns;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if ((gait.heel_strike_mask & (1u << leg)) != 0) {
      on_heel_strike(static_cast<Leg>(leg), gait.source_stamp_ns, out.cycle_complete_mask);
    }
  }

  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const JointPolicy& jp = switch_.active(leg_of(j)).joints[j];
    Rmp& rmp = rmps_[j];
    if (rmp.step(gait.phase_rad(i), gait.omega_rad_s, gait.amplitude(i), dt_s, jp.shape_weights,
                 jp.goal_rad) == StepStatus::kNonFiniteResult) {
      ++counters_.nonfinite_results;
    }
    const JointGains gains = gain_schedules_[j].evaluate(gait.phase_rad(i), jp.gain_weights);
    if (gains.clamped) ++counters_.gain_clamped;
    out.q_d_rad(i) = rmp.q_rad();
    out.qd_d_rad_s(i) = rmp.qd_rad_s();
    out.qdd_d_rad_s2(i) = rmp.qdd_rad_s2();
    out.kp_nm_per_rad(i) = gains.kp_nm_per_rad;
    out.kd_nm_s_per_rad(i) = gains.kd_nm_s_per_rad;
  }
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const Policy& p = switch_.active(static_cast<Leg>(leg));
    out.policy_id[leg] = p.policy_id;
    out.rollout_id[leg] = p.rollout_id;
  }

  record_.seq = gait.seq;
  record_.stamp_ns = gait.source_stamp_ns;
  record_.phase_rad = gait.phase_rad;
  record_.q_rad = measured.q_rad;
  record_.q_d_rad = out.q_d_rad;
  record_.q_intent_rad = measured.q_intent_rad;
  record_.cuff_force_n = measured.cuff_force_n;
  record_.kp_nm_per_rad = out.kp_nm_per_rad;
  record_.qdd_d_rad_s2 = out.qdd_d_rad_s2;
  recorder_.push(record_, gait.state == GaitState::kWalking);
  counters_.recorder_overflow_samples = recorder_.overflow_samples();

  ++counters_.samples;
  has_last_ = true;
  last_seq_ = gait.seq;
  last_stamp_ns_ = gait.source_stamp_ns;
  last_output_ = out;
  return out;
}

}  // namespace exo::motion
