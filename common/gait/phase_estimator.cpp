#include "gait/phase_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace exo::gait {
namespace {

constexpr double kNsToS = 1e-9;
// Sub-step of the integration when frames are late: keeps kappa*h and h/tau small.
constexpr double kMaxSubstepS = 0.002;
constexpr int kMaxSubsteps = 500;

constexpr std::uint8_t leg_bit(std::size_t leg) { return static_cast<std::uint8_t>(1u << leg); }

std::int64_t seconds_to_ns(double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); }

}  // namespace

namespace {

struct Problem {
  const char* key;
  const char* what;
};

// The first unusable setting, as a key path below the estimator's node and a problem.
std::optional<Problem> first_problem(const PhaseEstimatorConfig& c) {
  const auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!std::isfinite(c.kappa) || c.kappa < 0.0) return Problem{"coupling.kappa", "must be >= 0"};
  if (!std::isfinite(c.knee_phase_bias_rad) || std::abs(c.knee_phase_bias_rad) > kPi) {
    return Problem{"coupling.knee_phase_bias_rad", "must lie in [-pi, pi]"};
  }
  if (!(c.reset_time_constant_s >= 0.005 && c.reset_time_constant_s <= 1.0)) {
    return Problem{"reset.time_constant_s", "must lie in [0.005, 1]"};
  }
  if (!(c.reset_max_rate_fraction > 0.0 && c.reset_max_rate_fraction < 1.0)) {
    return Problem{"reset.max_rate_fraction", "must lie in (0, 1) so the phase never runs back"};
  }
  if (!finite_pos(c.min_period_s)) return Problem{"frequency.min_period_s", "must be > 0"};
  if (!std::isfinite(c.max_period_s) || c.max_period_s <= c.min_period_s) {
    return Problem{"frequency.max_period_s", "must exceed min_period_s"};
  }
  if (!(c.nominal_period_s >= c.min_period_s && c.nominal_period_s <= c.max_period_s)) {
    return Problem{"frequency.nominal_period_s", "must lie within [min_period_s, max_period_s]"};
  }
  if (!(c.frequency_gain > 0.0 && c.frequency_gain <= 1.0)) {
    return Problem{"frequency.gain", "must lie in (0, 1]"};
  }
  if (!(c.debounce_s >= 0.0 && c.debounce_s * 4.0 <= c.min_period_s)) {
    return Problem{"contacts.debounce_s", "must lie in [0, frequency.min_period_s / 4]"};
  }
  if (!(c.miss_tolerance > 0.0 && c.miss_tolerance < 1.0)) {
    return Problem{"events.miss_tolerance", "must lie in (0, 1)"};
  }
  if (!std::isfinite(c.stop_timeout_s) || !(c.stop_timeout_s > c.min_period_s)) {
    return Problem{"events.stop_timeout_s", "must exceed frequency.min_period_s"};
  }
  if (c.start_steps < 1) return Problem{"events.start_steps", "must be >= 1"};
  if (!finite_pos(c.amplitude_tau_s)) return Problem{"amplitude.tau_s", "must be > 0"};
  if (!finite_pos(c.amplitude_mu)) return Problem{"amplitude.mu", "must be > 0"};
  if (!c.amplitude_r0.allFinite() || (c.amplitude_r0.array() < 0.0).any()) {
    return Problem{"amplitude.r0", "must be finite and >= 0"};
  }
  if (!finite_pos(c.standing_phase_decay_s)) {
    return Problem{"amplitude.standing_phase_decay_s", "must be > 0"};
  }
  return std::nullopt;
}

}  // namespace

std::optional<std::string> PhaseEstimatorConfig::validate() const {
  if (auto p = first_problem(*this)) return std::string(p->key) + ": " + p->what;
  return std::nullopt;
}

PhaseEstimatorConfig PhaseEstimatorConfig::from_config(const config::Node& node) {
  PhaseEstimatorConfig c;
  if (auto n = node.child_if("coupling")) {
    c.kappa = n->get_or_in("kappa", c.kappa, 0.0, 50.0);
    c.knee_phase_bias_rad = n->get_or_in("knee_phase_bias_rad", c.knee_phase_bias_rad, -kPi, kPi);
  }
  if (auto n = node.child_if("reset")) {
    c.reset_time_constant_s = n->get_or_in("time_constant_s", c.reset_time_constant_s, 0.005, 1.0);
    c.reset_max_rate_fraction =
        n->get_or_in("max_rate_fraction", c.reset_max_rate_fraction, 0.01, 0.95);
  }
  if (auto n = node.child_if("frequency")) {
    c.nominal_period_s = n->get_or_in("nominal_period_s", c.nominal_period_s, 0.1, 10.0);
    c.frequency_gain = n->get_or_in("gain", c.frequency_gain, 0.01, 1.0);
    c.min_period_s = n->get_or_in("min_period_s", c.min_period_s, 0.1, 10.0);
    c.max_period_s = n->get_or_in("max_period_s", c.max_period_s, 0.1, 10.0);
    if (c.max_period_s <= c.min_period_s) n->fail("max_period_s", "must exceed min_period_s");
    if (c.nominal_period_s < c.min_period_s || c.nominal_period_s > c.max_period_s) {
      n->fail("nominal_period_s", "must lie within [min_period_s, max_period_s]");
    }
  }
  if (auto n = node.child_if("contacts")) {
    c.debounce_s = n->get_or_in("debounce_s", c.debounce_s, 0.0, 0.2);
    if (c.debounce_s * 4.0 > c.min_period_s) {
      n->fail("debounce_s", "must be at most a quarter of frequency.min_period_s");
    }
  }
  if (auto n = node.child_if("events")) {
    c.miss_tolerance = n->get_or_in("miss_tolerance", c.miss_tolerance, 0.05, 0.95);
    c.stop_timeout_s = n->get_or_in("stop_timeout_s", c.stop_timeout_s, 0.1, 60.0);
    c.start_steps = n->get_or_in("start_steps", c.start_steps, 1, 10);
    if (c.stop_timeout_s <= c.min_period_s) {
      n->fail("stop_timeout_s", "must exceed frequency.min_period_s");
    }
  }
  if (auto n = node.child_if("amplitude")) {
    c.amplitude_tau_s = n->get_or_in("tau_s", c.amplitude_tau_s, 1e-3, 100.0);
    c.amplitude_mu = n->get_or_in("mu", c.amplitude_mu, 1e-3, 1000.0);
    if (n->has("r0")) {
      const auto r0 = n->get_list<double>("r0", kJoints, kJoints);
      for (std::size_t i = 0; i < kJoints; ++i) {
        if (r0[i] < 0.0 || r0[i] > 100.0) n->fail("r0", "values must lie in [0, 100]");
        c.amplitude_r0(static_cast<Eigen::Index>(i)) = r0[i];
      }
    }
    c.standing_phase_decay_s =
        n->get_or_in("standing_phase_decay_s", c.standing_phase_decay_s, 1e-3, 100.0);
  }
  // Cross-section checks (e.g. a default debounce against a shortened min_period_s).
  if (auto p = first_problem(c)) node.fail(p->key, p->what);
  return c;
}

namespace {
const PhaseEstimatorConfig& checked(const PhaseEstimatorConfig& c) {
  if (auto reason = c.validate()) throw std::invalid_argument("PhaseEstimator: " + *reason);
  return c;
}
}  // namespace

PhaseEstimator::PhaseEstimator(const PhaseEstimatorConfig& config)
    : config_(checked(config)),
      net_(config.kappa, config.knee_phase_bias_rad),
      offsets_(desired_offsets(config.knee_phase_bias_rad)),
      omega_(kTwoPi / config.nominal_period_s) {
  const std::int64_t hold = seconds_to_ns(config.debounce_s);
  for (auto& f : feet_) {
    f.heel = Debouncer(hold);
    f.toe = Debouncer(hold);
  }
  out_.omega_rad_s = 0.0;
  out_.omega_estimate_rad_s = omega_;
  out_.phase_rad = net_.phase();
}

const GaitOutput& PhaseEstimator::update(const GaitInput& input) noexcept {
  out_.heel_strike_mask = 0;
  out_.missed_mask = 0;
  if (!initialised_) {
    // A foot already on the ground at start-up is not a heel strike.
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      feet_[leg].heel.reset(input.heel_contact[leg]);
      feet_[leg].toe.reset(input.toe_contact[leg]);
    }
    last_stamp_ns_ = input.stamp_ns;
    initialised_ = true;
  } else if (input.stamp_ns <= last_stamp_ns_) {
    ++counters_.bad_stamps;
  } else {
    const std::int64_t now = input.stamp_ns;
    integrate(static_cast<double>(now - last_stamp_ns_) * kNsToS);
    last_stamp_ns_ = now;

    std::array<bool, kLegs> strike{};
    std::array<std::int64_t, kLegs> strike_ns{};
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      Foot& f = feet_[leg];
      const ContactEdge heel = f.heel.update(input.heel_contact[leg], now);
      const ContactEdge toe = f.toe.update(input.toe_contact[leg], now);
      if ((heel.changed && !heel.rising) || (toe.changed && !toe.rising)) f.lifted = true;
      if (heel.changed && heel.rising) {
        strike[leg] = true;
        strike_ns[leg] = heel.edge_ns;
      }
    }
    // Both feet in one frame is rare (double stance starts with one of them): earlier first.
    const bool right_first = !strike[1] || (strike[0] && strike_ns[0] <= strike_ns[1]);
    const std::size_t order[2] = {right_first ? 0u : 1u, right_first ? 1u : 0u};
    for (std::size_t leg : order) {
      if (strike[leg]) on_heel_strike(leg, strike_ns[leg], now);
    }
    check_misses_and_stop(now);
  }

  out_.phase_rad = net_.phase();
  out_.phase_rate_rad_s = last_rate_;
  out_.omega_rad_s = speed_ * omega_;
  out_.omega_estimate_rad_s = omega_;
  out_.amplitude = amplitude_;
  out_.step_count = step_count_;
  out_.state = state_;
  out_.free_running = feet_[0].misses > 0 || feet_[1].misses > 0;
  std::uint8_t contacts = 0;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    if (feet_[leg].heel.state()) contacts = static_cast<std::uint8_t>(contacts | leg_bit(leg));
    if (feet_[leg].toe.state()) contacts = static_cast<std::uint8_t>(contacts | leg_bit(leg + 2));
  }
  out_.contact_mask = contacts;
  counters_.chatter_events = 0;
  for (const Foot& f : feet_) {
    counters_.chatter_events += f.heel.chatter_events() + f.toe.chatter_events();
  }
  out_.counters = counters_;
  return out_;
}

void PhaseEstimator::integrate(double dt_s) noexcept {
  int n = static_cast<int>(std::ceil(dt_s / kMaxSubstepS));
  n = std::clamp(n, 1, kMaxSubsteps);
  const double h = dt_s / n;
  const double tau = config_.reset_time_constant_s;
  const double filter_den = 1.0 + 2.0 * h / tau + (h * h) / (tau * tau);
  const bool moving = state_ != GaitState::kStanding || have_any_;
  const JointVector r0 =
      state_ == GaitState::kStanding ? JointVector::Zero().eval() : config_.amplitude_r0;
  const double amp_decay = std::exp(-config_.amplitude_mu * h / config_.amplitude_tau_s);
  const double speed_decay = std::exp(-h / config_.standing_phase_decay_s);
  for (int s = 0; s < n; ++s) {
    if (!moving) speed_ *= speed_decay;
    const double max_rate = config_.reset_max_rate_fraction * speed_ * omega_;
    for (Eigen::Index i = 0; i < error_.size(); ++i) {
      // Critically damped absorption of the reset error, implicit Euler (stable for any h):
      //   u_dot = e / tau^2 - 2 u / tau,  e_dot = -u,  |u| <= f * omega.
      double u = (correction_(i) + h * error_(i) / (tau * tau)) / filter_den;
      u = std::clamp(u, -max_rate, max_rate);
      correction_(i) = u;
      error_(i) -= h * u;
    }
    last_rate_ = net_.step(h, speed_ * omega_, correction_);
    amplitude_ = r0 + (amplitude_ - r0) * amp_decay;
  }
}

void PhaseEstimator::on_heel_strike(std::size_t leg, std::int64_t edge_ns,
                                    std::int64_t now_ns) noexcept {
  Foot& f = feet_[leg];
  if (f.has_last) {
    const double period_s = static_cast<double>(edge_ns - f.last_hs_ns) * kNsToS;
    if (period_s < config_.min_period_s) {
      // A bounce or a glitch: not a step at all.
      ++counters_.rejected_periods;
      return;
    }
    // One stride of this foot spans exactly one heel strike of the other (walking alternates).
    const bool one_stride = f.other_strikes == 1;
    if (f.stride_valid && f.misses == 0) {
      if (period_s > config_.max_period_s) {
        ++counters_.rejected_periods;
      } else {
        const double measured = kTwoPi / period_s;
        if (first_measurement_) {
          omega_ = measured;
          first_measurement_ = false;
        } else {
          omega_ += config_.frequency_gain * (measured - omega_);  // Eq. 15
        }
      }
    } else if (f.stride_valid && one_stride && period_s <= config_.max_period_s) {
      // Overdue yet a single stride: omega was too high (see the header). Take the measurement.
      omega_ = kTwoPi / period_s;
      first_measurement_ = false;
    }
  }
  f.other_strikes = 0;
  feet_[leg == 0 ? 1 : 0].other_strikes += 1;
  f.has_last = true;
  f.last_hs_ns = edge_ns;
  f.stride_valid = true;
  f.lifted = false;
  f.misses = 0;
  ++step_count_;
  out_.heel_strike_mask = static_cast<std::uint8_t>(out_.heel_strike_mask | leg_bit(leg));
  have_any_ = true;
  last_any_ns_ = std::max(last_any_ns_, edge_ns);
  speed_ = 1.0;

  // Eq. 14 target: this leg's hip at 0 at its own heel strike, advanced to now.
  const double since_s = static_cast<double>(now_ns - edge_ns) * kNsToS;
  const double leg_shift = leg == static_cast<std::size_t>(Leg::kRight) ? kPi : 0.0;
  const JointVector& phase = net_.phase();
  for (Eigen::Index i = 0; i < error_.size(); ++i) {
    error_(i) = wrap_error(offsets_(i) + leg_shift + omega_ * since_s - phase(i));
  }

  if (state_ == GaitState::kStanding) {
    ++start_count_;
    if (start_count_ >= config_.start_steps) state_ = GaitState::kWalking;
  } else {
    const bool missing = feet_[0].misses > 0 || feet_[1].misses > 0;
    state_ = missing ? GaitState::kLost : GaitState::kWalking;
  }
}

void PhaseEstimator::check_misses_and_stop(std::int64_t now_ns) noexcept {
  if (have_any_ && static_cast<double>(now_ns - last_any_ns_) * kNsToS > config_.stop_timeout_s) {
    enter_standing();
    return;
  }
  if (state_ == GaitState::kStanding) return;
  const double period_s = kTwoPi / omega_;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    Foot& f = feet_[leg];
    if (!f.stride_valid || !f.lifted) continue;
    const double due_s = (f.misses + 1 + config_.miss_tolerance) * period_s;
    if (static_cast<double>(now_ns - f.last_hs_ns) * kNsToS > due_s) {
      ++f.misses;
      ++counters_.missed_heel_strikes;
      out_.missed_mask = static_cast<std::uint8_t>(out_.missed_mask | leg_bit(leg));
      state_ = GaitState::kLost;
    }
  }
}

void PhaseEstimator::enter_standing() noexcept {
  state_ = GaitState::kStanding;
  have_any_ = false;
  start_count_ = 0;
  first_measurement_ = true;
  for (Foot& f : feet_) {
    f.stride_valid = false;
    f.lifted = false;
    f.misses = 0;
    f.other_strikes = 0;
  }
}

}  // namespace exo::gait
