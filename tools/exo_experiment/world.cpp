#include "world.hpp"

#include <cmath>
#include <numbers>

namespace exo::experiment {

namespace {

constexpr double kDt = 0.001;  // the loop's 1 kHz
constexpr double kTwoPi = 2.0 * std::numbers::pi;

}  // namespace

double LegCycleMetrics::force_rms_n() const {
  return samples == 0 ? 0.0 : std::sqrt(force_sq_sum / (2.0 * static_cast<double>(samples)));
}

double LegCycleMetrics::tracking_rms_rad(std::size_t joint_in_leg) const {
  return samples == 0 ? 0.0 : std::sqrt(track_sq_sum[joint_in_leg] / static_cast<double>(samples));
}

World::World(const WorldConfig& config, const motion::Policy& start_policy)
    : plant_(config.sim),
      estimator_(config.gait),
      generator_(config.motion, start_policy),
      controller_(config.control),
      phase_source_(config.phase_source),
      intent_source_(config.intent_source) {
  controller_.request_mode(controller_.config().controller);
  q_prev_ = plant_.sensors().q_rad;
  for (std::size_t leg = 0; leg < kLegs; ++leg)
    last_phase_[leg] = plant_.truth().gait_phase_rad[leg];
}

std::uint8_t World::step() {
  plant_.step(kDt);
  ++k_;
  const sim::SensorOutputs& s = plant_.sensors();
  const sim::GroundTruth& truth = plant_.truth();
  const auto stamp = static_cast<std::int64_t>(k_) * 1'000'000;

  motion::GaitSample gs;
  gs.seq = k_;
  gs.source_stamp_ns = stamp;
  if (phase_source_ == PhaseSource::kEstimator) {
    gait::GaitInput in;
    in.stamp_ns = stamp;
    in.heel_contact = s.heel_contact;
    in.toe_contact = s.toe_contact;
    const gait::GaitOutput& g = estimator_.update(in);
    gs.phase_rad = g.phase_rad;
    gs.omega_rad_s = g.omega_rad_s;
    gs.amplitude = g.amplitude;
    gs.heel_strike_mask = g.heel_strike_mask;
    gs.state = static_cast<motion::GaitState>(static_cast<std::uint8_t>(g.state));
  } else {
    // The simulator's phase: a cycle boundary where a leg's phase wraps.
    double omega = 0.0;
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      const double phase = truth.gait_phase_rad[leg];
      double advance = phase - last_phase_[leg];
      if (advance < -std::numbers::pi) {
        advance += kTwoPi;
        gs.heel_strike_mask = static_cast<std::uint8_t>(gs.heel_strike_mask | (1U << leg));
      }
      omega += 0.5 * advance / kDt;
      last_phase_[leg] = phase;
    }
    for (std::size_t j = 0; j < kJoints; ++j) {
      gs.phase_rad[static_cast<Eigen::Index>(j)] =
          truth.gait_phase_rad[static_cast<std::size_t>(leg_of(j))];
    }
    gs.omega_rad_s = omega;
    gs.amplitude = JointVector::Ones();
    gs.state = motion::GaitState::kWalking;
  }

  motion::MeasuredSample m;
  m.q_rad = s.q_rad;
  m.q_intent_rad = intent_source_ == IntentSource::kTruth ? truth.pilot_intended_q_rad : s.q_rad;
  m.cuff_force_n = s.cuff_force_n;
  control::MeasuredState x;
  x.q_rad = s.q_rad;
  x.qd_rad_s = (s.q_rad - q_prev_) / kDt;  // exo_can_io differentiates positions too
  if (!started_) {
    generator_.reset(x.q_rad, x.qd_rad_s);
    started_ = true;
  }
  const motion::DesiredSample d = generator_.update(gs, m);
  control::ImpedanceReference ref;
  ref.q_d_rad = d.q_d_rad;
  ref.qd_d_rad_s = d.qd_d_rad_s;
  ref.qdd_d_rad_s2 = d.qdd_d_rad_s2;
  ref.kp_nm_rad = d.kp_nm_per_rad;
  ref.kd_nms_rad = d.kd_nm_s_per_rad;
  const control::ControlCommand& c = controller_.update(x, ref, kDt);
  plant_.set_torque_command(c.torque_nm);
  q_prev_ = s.q_rad;
  measure(gs.heel_strike_mask, d);
  return d.cycle_complete_mask;
}

void World::measure(std::uint8_t heel_strike_mask, const motion::DesiredSample& d) {
  const sim::GroundTruth& truth = plant_.truth();
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    LegCycleMetrics& o = open_[leg];
    if ((heel_strike_mask & (1U << leg)) != 0) {
      // The heel-strike sample is the first of the new cycle (as in the cycle recorder).
      closed_[leg] = o;
      o = LegCycleMetrics{};
    }
    const auto hip = static_cast<Eigen::Index>(2 * leg);
    const double q_hip = truth.exo_q_rad[hip];
    if (o.samples == 0) o.hip_min_rad = o.hip_max_rad = q_hip;
    o.hip_min_rad = std::min(o.hip_min_rad, q_hip);
    o.hip_max_rad = std::max(o.hip_max_rad, q_hip);
    for (Eigen::Index i = 0; i < 2; ++i) {
      const double f = truth.interaction_force_n[hip + i];
      o.force_sq_sum += f * f;
      o.force_peak_n = std::max(o.force_peak_n, std::abs(f));
      const double e = truth.exo_q_rad[hip + i] - truth.pilot_intended_q_rad[hip + i];
      o.track_sq_sum[static_cast<std::size_t>(i)] += e * e;
    }
    o.policy_id = d.policy_id[leg];
    ++o.samples;
  }
}

}  // namespace exo::experiment
