#pragma once
/// Deterministic samples of every IDL type: sample k of a type has every field set from k, so a
/// reader can rebuild the expected sample and compare it field by field (operator==).
/// Sequences are filled to sizes that vary with k, one of them to its bound.

#include <cstdint>
#include <string>

#include "exo_types/cycle_record.h"
#include "exo_types/desired_trajectory.h"
#include "exo_types/gait_phase.h"
#include "exo_types/intent_estimate.h"
#include "exo_types/intent_model.h"
#include "exo_types/joint_command.h"
#include "exo_types/policy.h"
#include "exo_types/sensor_frame.h"
#include "exo_types/service_status.h"

namespace exo::test {

inline double val(std::uint64_t k, int field, int i = 0) {
  // Distinct, exactly representable values (no rounding surprises across the wire).
  return static_cast<double>(k) * 1000.0 + field * 10.0 + i + 0.25;
}

template <typename A>
void fill_array(A& a, std::uint64_t k, int field) {
  for (std::size_t i = 0; i < a.size(); ++i)
    a[i] = static_cast<typename A::value_type>(val(k, field, static_cast<int>(i)));
}

inline void make(exo::SensorFrame& s, std::uint64_t k) {
  s.seq(k);
  s.source_stamp_ns(static_cast<long long>(k * 1'000'000 + 7));
  fill_array(s.q_rad(), k, 1);
  fill_array(s.qd_rad_s(), k, 2);
  fill_array(s.torque_measured_nm(), k, 3);
  fill_array(s.cuff_force_n(), k, 4);
  s.heel_contact()[0] = (k % 2) == 0;
  s.heel_contact()[1] = (k % 3) == 0;
  s.toe_contact()[0] = (k % 5) == 0;
  s.toe_contact()[1] = true;
  fill_array(s.incline_rad(), k, 5);
  for (std::size_t i = 0; i < 4; ++i) s.statusword()[i] = static_cast<uint16_t>(0x0237 + k + i);
  s.arrived_mask(static_cast<uint32_t>(0xABCD0000u + k));
}

inline void make(exo::GaitPhase& s, std::uint64_t k) {
  s.seq(k);
  s.source_stamp_ns(static_cast<long long>(k * 3));
  fill_array(s.phase_rad(), k, 1);
  s.omega_rad_s(val(k, 2));
  fill_array(s.amplitude(), k, 3);
  s.step_count(static_cast<uint32_t>(k * 2));
  s.heel_strike_mask(static_cast<uint8_t>(k % 4));
  s.state(static_cast<exo::GaitState>(k % 3));
}

inline void make(exo::IntentEstimate& s, std::uint64_t k) {
  s.seq(k);
  s.source_stamp_ns(static_cast<long long>(k * 5));
  fill_array(s.q_intent_rad(), k, 1);
  fill_array(s.variance_rad2(), k, 2);
  s.model_id(static_cast<uint32_t>(k + 11));
}

inline void make(exo::DesiredTrajectory& s, std::uint64_t k) {
  s.seq(k);
  s.source_stamp_ns(static_cast<long long>(k * 7));
  fill_array(s.q_d_rad(), k, 1);
  fill_array(s.qd_d_rad_s(), k, 2);
  fill_array(s.qdd_d_rad_s2(), k, 3);
  fill_array(s.kp_nm_per_rad(), k, 4);
  fill_array(s.kd_nm_s_per_rad(), k, 5);
  s.policy_id({static_cast<uint32_t>(k + 1), static_cast<uint32_t>(k + 3)});
  s.rollout_id({static_cast<uint32_t>(k + 2), static_cast<uint32_t>(k + 4)});
}

inline void make(exo::JointCommand& s, std::uint64_t k) {
  s.seq(k);
  s.source_stamp_ns(static_cast<long long>(k * 9));
  fill_array(s.torque_nm(), k, 1);
  s.mode(static_cast<exo::ControlMode>(k % 5));
}

template <typename V>
void fill_seq(V& v, std::size_t n, std::uint64_t k, int field) {
  v.resize(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = val(k, field, static_cast<int>(i));
}

inline void make(exo::Policy& s, std::uint64_t k) {
  s.policy_id(static_cast<uint32_t>(k + 1));
  s.rollout_id(static_cast<uint32_t>(k + 3));
  s.update_count(static_cast<uint32_t>(k));
  s.exploring(k % 2 == 1);
  for (std::size_t j = 0; j < 4; ++j) {
    auto& jp = s.joints()[j];
    const std::size_t n = j == 0 ? 64 : 10 + (k % 20);  // joint 0 at the bound
    fill_seq(jp.shape_weights(), n, k, static_cast<int>(j * 10 + 1));
    fill_seq(jp.gain_weights(), n, k, static_cast<int>(j * 10 + 2));
    jp.goal_rad(val(k, static_cast<int>(j * 10 + 3)));
    fill_seq(jp.shape_noise(), k % 2 == 1 ? n : 0, k, static_cast<int>(j * 10 + 4));
    fill_seq(jp.gain_noise(), k % 2 == 1 ? n : 0, k, static_cast<int>(j * 10 + 5));
    jp.goal_noise_rad(val(k, static_cast<int>(j * 10 + 6)));
  }
}

inline void make(exo::CycleRecord& s, std::uint64_t k) {
  s.policy_id(static_cast<uint32_t>(k + 1));
  s.rollout_id(static_cast<uint32_t>(k + 2));
  s.cycle_index(k);
  s.leg(static_cast<uint8_t>(k % 2));
  s.start_stamp_ns(static_cast<long long>(k * 11));
  s.duration_ns(static_cast<long long>(1'100'000'000 + k));
  s.first_seq(k * 1000);
  s.last_seq(k * 1000 + 999);
  s.missing_samples(static_cast<uint32_t>(k % 7));
  const std::size_t n = k % 2 == 0 ? 200 : 100;  // every other one at the bound
  s.points().resize(n);
  for (std::size_t p = 0; p < n; ++p) {
    auto& pt = s.points()[p];
    pt.phase_rad(val(k, 1, static_cast<int>(p)));
    fill_array(pt.q_rad(), k + p, 2);
    fill_array(pt.q_d_rad(), k + p, 3);
    fill_array(pt.q_intent_rad(), k + p, 4);
    fill_array(pt.cuff_force_n(), k + p, 5);
    fill_array(pt.kp_nm_per_rad(), k + p, 6);
    fill_array(pt.qdd_d_rad_s2(), k + p, 7);
  }
}

inline void make(exo::IntentModel& s, std::uint64_t k) {
  const std::size_t m = k % 2 == 0 ? 100 : 20;  // every other one at the bound
  const std::size_t d = 2;
  s.model_id(static_cast<uint32_t>(k + 1));
  s.input_dim(static_cast<uint16_t>(d));
  s.num_inducing(static_cast<uint16_t>(m));
  for (std::size_t j = 0; j < 4; ++j) {
    auto& jm = s.joints()[j];
    const int f = static_cast<int>(j * 10);
    fill_seq(jm.input_mean(), d, k, f + 1);
    fill_seq(jm.input_scale(), d, k, f + 2);
    jm.output_mean_rad(val(k, f + 3));
    fill_seq(jm.length_scales(), d, k, f + 4);
    jm.signal_variance(val(k, f + 5));
    jm.noise_variance(val(k, f + 6));
    fill_seq(jm.inducing_inputs(), m * d, k, f + 7);
    fill_seq(jm.alpha(), m, k, f + 8);
    fill_seq(jm.l_m(), m * m, k, f + 9);
    fill_seq(jm.l_q(), m * m, k, f + 10);
  }
}

inline void make(exo::ServiceStatus& s, std::uint64_t k) {
  s.service("exo_probe_" + std::to_string(k));
  s.instance(std::string(64, static_cast<char>('a' + k % 26)));  // at the bound
  s.stamp_ns(static_cast<long long>(k * 13));
  s.state(static_cast<exo::ServiceState>(k % 7));
  auto& l = s.loop();
  l.cycles(k);
  l.overruns(k / 2);
  l.period_mean_us(val(k, 1));
  l.jitter_p99_us(val(k, 2));
  l.latency_p50_us(val(k, 3));
  l.latency_p99_us(val(k, 4));
  l.latency_p999_us(val(k, 5));
  l.latency_max_us(val(k, 6));
  s.deadline_misses(k + 1);
  s.seq_gaps(k + 2);
  s.samples_lost(k + 3);
  s.rejected_samples(k + 4);
  s.liveliness_changes(k + 5);
  s.counters().resize(32);
  for (std::size_t i = 0; i < 32; ++i) {
    s.counters()[i].name("counter_" + std::to_string(i));
    s.counters()[i].value(k * 100 + i);
  }
  s.message("probe message " + std::to_string(k));
}

}  // namespace exo::test
