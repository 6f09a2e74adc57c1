#include "sim/simulator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace exo::sim {

namespace {

using control::LegModel;
using control::LegTrig;
using control::Mat2;
using control::Segment;
using control::Vec2;

constexpr double kDegToRad = M_PI / 180.0;
constexpr Eigen::Index kExoQ = 0;
constexpr Eigen::Index kExoQd = 4;
constexpr Eigen::Index kPilotQ = 8;
constexpr Eigen::Index kPilotQd = 12;

// Seeds of the independent random streams (gait variability, sensor noise, switch chatter).
constexpr std::uint64_t kGaitStream = 0;
constexpr std::uint64_t kSensorStream = 1;
constexpr std::uint64_t kSwitchStream = 2;

std::uint64_t gait_seed(std::uint64_t seed) noexcept {
  return Rng::stream(seed, kGaitStream).next();
}

const SimConfig& validated(const SimConfig& c) {
  c.validate();
  return c;
}

}  // namespace

Simulator::Simulator(const SimConfig& config)
    : config_(validated(config)),
      exo_(config_.exo),
      pilot_(config_.pilot),
      gait_(config_.profile, config_.harmonics, gait_seed(config_.seed)),
      max_substep_s_(1.0 / config_.rate_hz),
      cuffs_attached_(config_.cuffs_attached) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    stop_min_rad_(i) = config_.limits.min_deg.of(j) * kDegToRad;
    stop_max_rad_(i) = config_.limits.max_deg.of(j) * kDegToRad;
  }
  reset(config_.seed);
}

void Simulator::reset(std::uint64_t seed) noexcept {
  gait_.reset(gait_seed(seed));
  sensor_rng_ = Rng::stream(seed, kSensorStream);
  switch_rng_ = Rng::stream(seed, kSwitchStream);
  truth_.time_s = 0.0;
  truth_.step = 0;
  command_nm_.setZero();
  applied_nm_.setZero();
  update_intended();
  // Both bodies start on the intended motion, so there is no start-up transient in the cuffs.
  x_.segment<4>(kExoQ) = intended_.q_rad;
  x_.segment<4>(kExoQd) = intended_.qd_rad_s;
  x_.segment<4>(kPilotQ) = intended_.q_rad;
  x_.segment<4>(kPilotQd) = intended_.qd_rad_s;
  for (std::size_t l = 0; l < kLegs; ++l) {
    const Leg leg = static_cast<Leg>(l);
    switch_true_[2 * l] = gait_.heel_contact(leg);
    switch_true_[2 * l + 1] = gait_.toe_contact(leg);
  }
  switch_out_ = switch_true_;
  chatter_until_s_.fill(-std::numeric_limits<double>::infinity());
  heel_miss_pending_.fill(false);
  heel_masked_.fill(false);
  hidden_strikes_.fill(0);
  next_cadence_change_ = 0;
  update_outputs();
}

void Simulator::set_torque_command(const JointVector& torque_nm) noexcept {
  for (Eigen::Index j = 0; j < torque_nm.size(); ++j) {
    command_nm_(j) = std::isfinite(torque_nm(j)) ? torque_nm(j) : 0.0;
  }
}

void Simulator::set_drive_enabled(std::size_t joint, bool enabled) noexcept {
  if (joint < kJoints) drive_enabled_[joint] = enabled;
}

bool Simulator::set_sensor_valid(SensorKind kind, std::size_t index, bool valid) noexcept {
  SensorValidity& v = sensors_.valid;
  const auto set = [&](auto& arr) {
    if (index >= arr.size()) return false;
    arr[index] = valid;
    return true;
  };
  switch (kind) {
    case SensorKind::kEncoder:
      return set(v.encoder);
    case SensorKind::kTorque:
      return set(v.torque);
    case SensorKind::kCuffForce:
      return set(v.cuff_force);
    case SensorKind::kHeelSwitch:
      return set(v.heel_switch);
    case SensorKind::kToeSwitch:
      return set(v.toe_switch);
    case SensorKind::kInclinometer:
      return set(v.inclinometer);
  }
  return false;
}

void Simulator::miss_next_heel_strike(Leg leg) noexcept {
  const auto l = static_cast<std::size_t>(leg);
  if (l < kLegs) heel_miss_pending_[l] = true;
}

void Simulator::set_state(const JointVector& exo_q, const JointVector& exo_qd,
                          const JointVector& pilot_q, const JointVector& pilot_qd) noexcept {
  x_.segment<4>(kExoQ) = exo_q;
  x_.segment<4>(kExoQd) = exo_qd;
  x_.segment<4>(kPilotQ) = pilot_q;
  x_.segment<4>(kPilotQd) = pilot_qd;
  update_outputs();
}

double Simulator::stop_torque(std::size_t joint, double q, double qd) const noexcept {
  const auto i = static_cast<Eigen::Index>(joint);
  const JointLimits& lim = config_.limits;
  if (q < stop_min_rad_(i)) {
    return lim.stiffness_nm_rad * (stop_min_rad_(i) - q) - lim.damping_nms_rad * std::min(qd, 0.0);
  }
  if (q > stop_max_rad_(i)) {
    return lim.stiffness_nm_rad * (stop_max_rad_(i) - q) - lim.damping_nms_rad * std::max(qd, 0.0);
  }
  return 0.0;
}

Simulator::Eval Simulator::evaluate(const State& x) const noexcept {
  Eval e;
  const bool locked = gait_.hip_locked();
  const MuscleParams& mus = config_.muscle;
  for (std::size_t l = 0; l < kLegs; ++l) {
    const Leg leg = static_cast<Leg>(l);
    const auto i0 = static_cast<Eigen::Index>(2 * l);
    const Vec2 qe = x.segment<2>(kExoQ + i0);
    const Vec2 qde = x.segment<2>(kExoQd + i0);
    const Vec2 qp = x.segment<2>(kPilotQ + i0);
    const Vec2 qdp = x.segment<2>(kPilotQd + i0);
    const LegModel& me = exo_.leg(leg);
    const LegModel& mp = pilot_.leg(leg);
    const LegTrig te = LegTrig::of(qe);
    const LegTrig tp = LegTrig::of(qp);
    const control::LegDynamicsTerms dyn_e = me.terms(te, qde);
    const control::LegDynamicsTerms dyn_p = mp.terms(tp, qdp);

    Vec2 tau_e = applied_nm_.segment<2>(i0);
    Vec2 tau_cuff_p = Vec2::Zero();
    for (int s = 0; s < 2; ++s) {
      const Segment seg = s == 0 ? Segment::kThigh : Segment::kShank;
      const CuffParams& cuff = s == 0 ? config_.thigh_cuff : config_.shank_cuff;
      const Mat2 je = me.point_jacobian(te, seg, cuff.position_m);
      const Mat2 jp = mp.point_jacobian(tp, seg, cuff.position_m);
      const Vec2 dx =
          me.point_position(te, seg, cuff.position_m) - mp.point_position(tp, seg, cuff.position_m);
      const Vec2 dv = je * qde - jp * qdp;
      const Vec2 force = cuffs_attached_ ? Vec2(cuff.stiffness_n_m * dx + cuff.damping_ns_m * dv)
                                         : Vec2::Zero();  // exo on pilot
      tau_cuff_p += jp.transpose() * force;
      tau_e -= je.transpose() * force;
      // The column of the segment's own joint is the flexion direction of the cuff point; its
      // length is the cuff position, never zero (checked in SimConfig::validate).
      const Vec2 normal = je.col(s) / cuff.position_m;
      e.cuff_normal_n(i0 + s) = normal.dot(force);
    }
    e.cuff_torque_pilot_nm.segment<2>(i0) = tau_cuff_p;

    Vec2 tau_p = tau_cuff_p;
    for (int k = 0; k < 2; ++k) {
      const auto j = static_cast<std::size_t>(i0 + k);
      const Eigen::Index ji = i0 + k;
      double m = mus.stiffness_nm_rad.of(j) * (intended_.q_rad(ji) - qp(k)) +
                 mus.damping_nms_rad.of(j) * (intended_.qd_rad_s(ji) - qdp(k)) +
                 feedforward_nm_(ji);
      if (mus.gravity_compensation) m += dyn_p.gravity(k);
      const double limit = mus.torque_limit_nm.of(j);
      m = std::clamp(m, -limit, limit);
      e.muscle_nm(ji) = m;
      tau_p(k) += m + stop_torque(j, qp(k), qdp(k));
      tau_e(k) += stop_torque(j, qe(k), qde(k));
    }
    e.derivative.segment<2>(kExoQ + i0) = qde;
    e.derivative.segment<2>(kExoQd + i0) = LegModel::forward_dynamics(dyn_e, tau_e, locked);
    e.derivative.segment<2>(kPilotQ + i0) = qdp;
    e.derivative.segment<2>(kPilotQd + i0) = LegModel::forward_dynamics(dyn_p, tau_p, locked);
  }
  return e;
}

void Simulator::update_intended() noexcept {
  intended_ = gait_.intended();
  if (config_.muscle.feedforward) {
    feedforward_nm_ =
        pilot_.inverse_dynamics(intended_.q_rad, intended_.qd_rad_s, intended_.qdd_rad_s2) +
        pilot_.friction_torque(intended_.qd_rad_s);
    // Gravity is compensated at the actual posture (MuscleParams), not at the intended one.
    feedforward_nm_ -= pilot_.gravity_torque(intended_.q_rad);
  } else {
    feedforward_nm_.setZero();
  }
}

void Simulator::substep(double h) noexcept {
  // Drive: saturate, then first-order lag (exact discretisation for a held target).
  const double tc = config_.drive.time_constant_s;
  const double alpha = tc > 0.0 ? -std::expm1(-h / tc) : 1.0;
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double limit = config_.drive.torque_limit_nm.of(j);
    const double target = drive_enabled_[j] ? std::clamp(command_nm_(i), -limit, limit) : 0.0;
    applied_nm_(i) += alpha * (target - applied_nm_(i));
  }

  if (config_.integrator == Integrator::kRk4) {
    const State k1 = evaluate(x_).derivative;
    const State k2 = evaluate(x_ + 0.5 * h * k1).derivative;
    const State k3 = evaluate(x_ + 0.5 * h * k2).derivative;
    const State k4 = evaluate(x_ + h * k3).derivative;
    x_ += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  } else {
    // Semi-implicit (symplectic) Euler: velocities first, positions with the new velocities.
    const State d = evaluate(x_).derivative;
    x_.segment<4>(kExoQd) += h * d.segment<4>(kExoQd);
    x_.segment<4>(kPilotQd) += h * d.segment<4>(kPilotQd);
    x_.segment<4>(kExoQ) += h * x_.segment<4>(kExoQd);
    x_.segment<4>(kPilotQ) += h * x_.segment<4>(kPilotQd);
  }
  if (gait_.hip_locked()) {
    // The support holds both hips exactly; integration round-off must not creep in.
    for (Eigen::Index hip : {Eigen::Index{0}, Eigen::Index{2}}) {
      x_(kExoQ + hip) = intended_.q_rad(hip);
      x_(kPilotQ + hip) = intended_.q_rad(hip);
      x_(kExoQd + hip) = 0.0;
      x_(kPilotQd + hip) = 0.0;
    }
  }

  // A change due by now applies before the gait clock moves, so the first heel strike at or
  // after `at_s` already draws its period from the new cadence.
  const std::vector<CadenceChange>& changes = config_.cadence_changes;
  while (next_cadence_change_ < changes.size() &&
         truth_.time_s + h >= changes[next_cadence_change_].at_s) {
    (void)gait_.set_cadence_factor(changes[next_cadence_change_].factor);
    ++next_cadence_change_;
  }
  gait_.advance(h);
  truth_.time_s += h;
  ++truth_.step;
  update_intended();
  update_switches(h);
}

void Simulator::update_switches(double dt_s) noexcept {
  const double t = truth_.time_s;
  const double window = config_.sensors.switch_chatter_s;
  const double p = config_.sensors.switch_toggle_probability;
  for (std::size_t l = 0; l < kLegs; ++l) {
    const Leg leg = static_cast<Leg>(l);
    const bool now[2] = {gait_.heel_contact(leg), gait_.toe_contact(leg)};
    for (std::size_t k = 0; k < 2; ++k) {
      const std::size_t s = 2 * l + k;
      if (now[k] != switch_true_[s]) {
        switch_true_[s] = now[k];
        chatter_until_s_[s] = t + window;
        if (k == 0) {
          // Missed heel strike: the switch does not close for this stance, and does not bounce
          // when the heel lifts (it never closed).
          if (now[k] && heel_miss_pending_[l]) {
            heel_miss_pending_[l] = false;
            heel_masked_[l] = true;
            ++hidden_strikes_[l];
          } else if (!now[k] && heel_masked_[l]) {
            heel_masked_[l] = false;
            chatter_until_s_[s] = -std::numeric_limits<double>::infinity();
          }
        }
      }
      if (k == 0 && heel_masked_[l]) {
        switch_out_[s] = false;
      } else if (t < chatter_until_s_[s] - 0.5 * dt_s) {
        // A bouncing contact: the output flips at random while the window lasts.
        if (switch_rng_.uniform() < p) switch_out_[s] = !switch_out_[s];
      } else {
        switch_out_[s] = switch_true_[s];
      }
    }
  }
}

void Simulator::update_outputs() noexcept {
  const Eval e = evaluate(x_);
  GroundTruth& g = truth_;
  g.exo_q_rad = x_.segment<4>(kExoQ);
  g.exo_qd_rad_s = x_.segment<4>(kExoQd);
  g.pilot_q_rad = x_.segment<4>(kPilotQ);
  g.pilot_qd_rad_s = x_.segment<4>(kPilotQd);
  g.pilot_intended_q_rad = intended_.q_rad;
  g.pilot_intended_qd_rad_s = intended_.qd_rad_s;
  g.torque_command_nm = command_nm_;
  g.torque_applied_nm = applied_nm_;
  g.interaction_force_n = e.cuff_normal_n;
  g.interaction_torque_nm = e.cuff_torque_pilot_nm;
  g.muscle_torque_nm = e.muscle_nm;
  for (std::size_t l = 0; l < kLegs; ++l) {
    const Leg leg = static_cast<Leg>(l);
    g.gait_phase_rad[l] = gait_.phase_rad(leg);
    g.heel_contact[l] = gait_.heel_contact(leg);
    g.toe_contact[l] = gait_.toe_contact(leg);
    g.heel_strikes[l] = gait_.heel_strikes(leg);
  }

  SensorOutputs& s = sensors_;
  const SensorParams& sp = config_.sensors;
  s.time_s = g.time_s;
  // Every noise sample is drawn whether or not its sensor is valid, so a dropout does not
  // shift the random numbers of the other sensors.
  for (std::size_t j = 0; j < kJoints; ++j) {
    const auto i = static_cast<Eigen::Index>(j);
    const double torque_noise = sp.torque_noise_std_nm * sensor_rng_.gaussian();
    const double force_noise = sp.cuff_noise_std_n * sensor_rng_.gaussian();
    if (s.valid.encoder[j]) {
      s.encoder_counts[j] = std::llround(g.exo_q_rad(i) * sp.encoder_counts_per_rad);
      s.q_rad(i) = static_cast<double>(s.encoder_counts[j]) / sp.encoder_counts_per_rad;
    }
    if (s.valid.torque[j]) s.torque_nm(i) = applied_nm_(i) + torque_noise;
    if (s.valid.cuff_force[j]) {
      s.cuff_force_n(i) = e.cuff_normal_n(i) + sp.cuff_offset_n[j] + force_noise;
    }
  }
  for (std::size_t l = 0; l < kLegs; ++l) {
    const double incline_noise = sp.inclinometer_noise_std_rad * sensor_rng_.gaussian();
    if (s.valid.heel_switch[l]) s.heel_contact[l] = switch_out_[2 * l];
    if (s.valid.toe_switch[l]) s.toe_contact[l] = switch_out_[2 * l + 1];
    if (s.valid.inclinometer[l]) {
      const auto hip = static_cast<Eigen::Index>(2 * l);
      const double thigh = g.pilot_q_rad(hip);
      const double angle = sp.inclinometer_segment == InclinometerSegment::kThigh
                               ? thigh
                               : thigh - g.pilot_q_rad(hip + 1);
      s.incline_rad[l] = angle + incline_noise;
    }
  }
}

void Simulator::step(double dt_s) noexcept {
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) return;
  // Tolerance so that dt = 1/rate in floating point is one sub-step, not two.
  const double n = std::max(1.0, std::ceil(dt_s / max_substep_s_ - 1e-9));
  const double h = dt_s / n;
  const auto count = static_cast<std::uint64_t>(n);
  for (std::uint64_t i = 0; i < count; ++i) substep(h);
  update_outputs();
}

}  // namespace exo::sim
