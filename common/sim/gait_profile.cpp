#include "sim/gait_profile.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace exo::sim {

namespace {

constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kDegToRad = M_PI / 180.0;

double frac(double x) noexcept { return x - std::floor(x); }

double range_of(const std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return *hi - *lo;
}

std::vector<double> to_rad(const std::vector<double>& deg) {
  std::vector<double> out(deg.size());
  std::transform(deg.begin(), deg.end(), out.begin(), [](double d) { return d * kDegToRad; });
  return out;
}

}  // namespace

// ---- GaitProfile ----

GaitProfile GaitProfile::from_config(const config::Node& node) {
  GaitProfile p;
  p.name = node.get<std::string>("name");
  p.description = node.get_or<std::string>("description", "");
  p.source = node.get_or<std::string>("source", "");

  const bool has_period = node.has("cycle_period_s");
  const bool has_cadence = node.has("cadence_steps_per_min");
  if (has_period == has_cadence) {
    node.fail("cycle_period_s", "give exactly one of cycle_period_s and cadence_steps_per_min");
  }
  if (has_period) {
    p.period_s = node.get_in("cycle_period_s", 0.3, 10.0);
  } else {
    // Two steps (one per leg) make one gait cycle.
    p.period_s = 120.0 / node.get_in("cadence_steps_per_min", 12.0, 400.0);
  }
  if (auto v = node.child_if("variability")) {
    p.period_std_frac = v->get_or_in("period_std_frac", 0.0, 0.0, 0.2);
    p.amplitude_std_frac = v->get_or_in("amplitude_std_frac", 0.0, 0.0, 0.2);
  }
  p.left_phase_offset = node.get_or_in("left_phase_offset", 0.5, 0.0, 0.999);

  if (auto e = node.child_if("events")) {
    GaitEvents ev;
    ev.heel_strike = e->get_in("heel_strike", 0.0, 0.999);
    ev.toe_strike = e->get_in("toe_strike", 0.0, 0.999);
    ev.heel_off = e->get_in("heel_off", 0.0, 0.999);
    ev.toe_off = e->get_in("toe_off", 0.0, 0.999);
    // Relative to heel strike (gait phase 0) the heel stays down until heel off, which is not
    // after toe off; the toe switch closes before it opens (it may close before heel strike,
    // as in stair descent, where the forefoot lands first).
    const auto rel = [&](double x) { return frac(x - ev.heel_strike); };
    if (!(rel(ev.heel_off) > 0.0 && rel(ev.heel_off) <= rel(ev.toe_off))) {
      e->fail("heel_off", "heel off must come after heel strike and not after toe off");
    }
    if (rel(ev.toe_strike) == rel(ev.toe_off)) {
      e->fail("toe_off", "toe off must differ from toe strike");
    }
    if (rel(ev.toe_strike) > rel(ev.heel_off) && rel(ev.toe_strike) < rel(ev.toe_off)) {
      e->fail("toe_strike", "the toe must be down before the heel lifts");
    }
    p.events = ev;
  }

  p.swing_legs = node.get_enum_or(
      "swing_legs", SwingLegs::kBoth,
      {{"both", SwingLegs::kBoth}, {"right", SwingLegs::kRight}, {"left", SwingLegs::kLeft}});
  if (auto r = node.child_if("rest_pose_deg")) {
    p.rest_hip_deg = r->get_in("hip", -30.0, 120.0);
    p.rest_knee_deg = r->get_in("knee", 0.0, 130.0);
  } else if (p.swing_legs != SwingLegs::kBoth) {
    node.fail("rest_pose_deg", "required when swing_legs is not 'both'");
  }
  if (node.has("hip_locked_deg")) p.hip_locked_deg = node.get_in("hip_locked_deg", -30.0, 120.0);

  const config::Node samples = node.child("samples_deg");
  constexpr std::size_t kMinSamples = 8;
  constexpr std::size_t kMaxSamples = 1000;
  p.knee_deg = samples.get_list<double>("knee", kMinSamples, kMaxSamples);
  if (p.hip_locked_deg && !samples.has("hip")) {
    p.hip_deg.clear();
  } else {
    p.hip_deg = samples.get_list<double>("hip", kMinSamples, kMaxSamples);
    if (p.hip_deg.size() != p.knee_deg.size()) {
      samples.fail("hip", "has " + std::to_string(p.hip_deg.size()) + " samples, knee has " +
                              std::to_string(p.knee_deg.size()));
    }
  }
  for (std::size_t i = 0; i < p.hip_deg.size(); ++i) {
    if (p.hip_deg[i] < -40.0 || p.hip_deg[i] > 130.0) {
      samples.fail("hip[" + std::to_string(i) + "]", "hip angle outside [-40, 130] deg");
    }
  }
  for (std::size_t i = 0; i < p.knee_deg.size(); ++i) {
    if (p.knee_deg[i] < -5.0 || p.knee_deg[i] > 140.0) {
      samples.fail("knee[" + std::to_string(i) + "]", "knee angle outside [-5, 140] deg");
    }
  }
  return p;
}

GaitProfile GaitProfile::load(const std::string& path) {
  return config::load_file<GaitProfile>(path);
}

double GaitProfile::hip_range_deg() const { return range_of(hip_deg); }
double GaitProfile::knee_range_deg() const { return range_of(knee_deg); }

// ---- FourierCurve ----

FourierCurve::FourierCurve(double constant) noexcept { a_[0] = constant; }

FourierCurve::FourierCurve(const std::vector<double>& samples, int harmonics) {
  const std::size_t n = samples.size();
  if (harmonics < 0 || harmonics > kMaxHarmonics || 2 * static_cast<std::size_t>(harmonics) >= n) {
    throw std::invalid_argument("FourierCurve: " + std::to_string(harmonics) +
                                " harmonics need more than " + std::to_string(2 * harmonics) +
                                " samples and at most " + std::to_string(kMaxHarmonics) +
                                " harmonics; got " + std::to_string(n) + " samples");
  }
  harmonics_ = harmonics;
  const double dn = static_cast<double>(n);
  double sum = 0.0;
  for (double x : samples) sum += x;
  a_[0] = sum / dn;
  for (int h = 1; h <= harmonics; ++h) {
    double a = 0.0;
    double b = 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double theta = kTwoPi * static_cast<double>(h) * static_cast<double>(k) / dn;
      a += samples[k] * std::cos(theta);
      b += samples[k] * std::sin(theta);
    }
    a_[static_cast<std::size_t>(h)] = 2.0 * a / dn;
    b_[static_cast<std::size_t>(h)] = 2.0 * b / dn;
  }
}

FourierCurve::Value FourierCurve::eval(double theta) const noexcept {
  const double c1 = std::cos(theta);
  const double s1 = std::sin(theta);
  double ch = 1.0;  // cos(h theta)
  double sh = 0.0;  // sin(h theta)
  Value v{a_[0], 0.0, 0.0};
  for (int h = 1; h <= harmonics_; ++h) {
    const double c_next = ch * c1 - sh * s1;
    sh = sh * c1 + ch * s1;
    ch = c_next;
    const auto i = static_cast<std::size_t>(h);
    const double dh = static_cast<double>(h);
    v.value += a_[i] * ch + b_[i] * sh;
    v.d1 += dh * (b_[i] * ch - a_[i] * sh);
    v.d2 -= dh * dh * (a_[i] * ch + b_[i] * sh);
  }
  return v;
}

// ---- GaitGenerator ----

GaitGenerator::GaitGenerator(const GaitProfile& profile, int harmonics, std::uint64_t seed)
    : hip_(profile.hip_deg.empty() ? FourierCurve(0.0)
                                   : FourierCurve(to_rad(profile.hip_deg), harmonics)),
      knee_(to_rad(profile.knee_deg), harmonics),
      mean_period_s_(profile.period_s),
      period_std_frac_(profile.period_std_frac),
      amplitude_std_frac_(profile.amplitude_std_frac),
      left_offset_(profile.left_phase_offset),
      heel_strike_(profile.events ? profile.events->heel_strike : 0.0),
      has_contacts_(profile.events.has_value()),
      hip_locked_(profile.hip_locked_deg.has_value()),
      hip_locked_rad_(profile.hip_locked_deg.value_or(0.0) * kDegToRad),
      rest_hip_rad_(profile.rest_hip_deg * kDegToRad),
      rest_knee_rad_(profile.rest_knee_deg * kDegToRad) {
  if (profile.hip_deg.empty() && !hip_locked_) {
    throw std::invalid_argument("GaitGenerator: profile '" + profile.name + "' has no hip samples");
  }
  if (has_contacts_) {
    const GaitEvents& e = *profile.events;
    events_.heel_strike = 0.0;
    events_.toe_strike = frac(e.toe_strike - e.heel_strike);
    events_.heel_off = frac(e.heel_off - e.heel_strike);
    events_.toe_off = frac(e.toe_off - e.heel_strike);
  }
  swings_[0] = profile.swing_legs != SwingLegs::kLeft;
  swings_[1] = profile.swing_legs != SwingLegs::kRight;
  reset(seed);
}

void GaitGenerator::reset(std::uint64_t seed) noexcept {
  rng_.reseed(seed);
  cadence_factor_ = 1.0;
  master_ = 0.0;
  strikes_ = {1, 0};  // t = 0 is the right leg's heel strike
  for (std::size_t l = 0; l < kLegs; ++l) {
    amp_from_[l] = 1.0;
    amp_to_[l] = draw_amplitude();
  }
  draw_period();
}

double GaitGenerator::draw_amplitude() noexcept {
  // Clipped at 3 sigma so that a rare draw cannot flip the curve or leave the joint range.
  const double g = std::clamp(rng_.gaussian(), -3.0, 3.0);
  return 1.0 + amplitude_std_frac_ * g;
}

void GaitGenerator::draw_period() noexcept {
  const double g = std::clamp(rng_.gaussian(), -3.0, 3.0);
  period_s_ = mean_period_s() * (1.0 + period_std_frac_ * g);
}

bool GaitGenerator::set_cadence_factor(double factor) noexcept {
  if (!std::isfinite(factor) || factor < 0.25 || factor > 4.0) return false;
  cadence_factor_ = factor;
  return true;
}

double GaitGenerator::leg_cycle_fraction(Leg leg) const noexcept {
  return leg == Leg::kRight ? master_ : frac(master_ - left_offset_);
}

void GaitGenerator::on_heel_strike(Leg leg) noexcept {
  const std::size_t l = idx(leg);
  ++strikes_[l];
  amp_from_[l] = amp_to_[l];
  amp_to_[l] = draw_amplitude();
  draw_period();
}

void GaitGenerator::advance(double dt_s) noexcept {
  const double left_before = leg_cycle_fraction(Leg::kLeft);
  master_ += dt_s / period_s_;
  bool right_strike = false;
  if (master_ >= 1.0) {
    master_ = frac(master_);
    right_strike = true;
  }
  const double left_after = leg_cycle_fraction(Leg::kLeft);
  // The left leg's fraction wraps exactly when it passes its heel strike.
  const bool left_strike = left_after < left_before;
  if (right_strike) on_heel_strike(Leg::kRight);
  if (left_strike) on_heel_strike(Leg::kLeft);
}

double GaitGenerator::phase_rad(Leg leg) const noexcept { return kTwoPi * leg_cycle_fraction(leg); }

bool GaitGenerator::heel_contact(Leg leg) const noexcept {
  if (!has_contacts_ || !swings_[idx(leg)]) return has_contacts_;
  return leg_cycle_fraction(leg) < events_.heel_off;
}

bool GaitGenerator::toe_contact(Leg leg) const noexcept {
  if (!has_contacts_ || !swings_[idx(leg)]) return has_contacts_;
  const double u = leg_cycle_fraction(leg);
  const double on = events_.toe_strike;
  const double off = events_.toe_off;
  // The interval wraps through heel strike when the toe lands first.
  return on <= off ? (u >= on && u < off) : (u >= on || u < off);
}

IntendedMotion GaitGenerator::intended() const noexcept {
  IntendedMotion m;
  const double omega = kTwoPi / period_s_;
  const double rate = 1.0 / period_s_;  // du/dt
  for (std::size_t l = 0; l < kLegs; ++l) {
    const Leg leg = static_cast<Leg>(l);
    const auto hip = static_cast<Eigen::Index>(2 * l);
    const auto knee = hip + 1;
    if (!swings_[l]) {
      m.q_rad(hip) = hip_locked_ ? hip_locked_rad_ : rest_hip_rad_;
      m.q_rad(knee) = rest_knee_rad_;
      continue;
    }
    const double u = leg_cycle_fraction(leg);
    const double theta = kTwoPi * (u + heel_strike_);
    const double delta = amp_to_[l] - amp_from_[l];
    const double a = amp_from_[l] + delta * (3.0 * u * u - 2.0 * u * u * u);
    const double a_d = delta * 6.0 * u * (1.0 - u) * rate;
    const double a_dd = delta * (6.0 - 12.0 * u) * rate * rate;
    const auto play = [&](const FourierCurve& curve, Eigen::Index j) {
      const FourierCurve::Value f = curve.eval(theta);
      const double dev = f.value - curve.mean();
      m.q_rad(j) = curve.mean() + a * dev;
      m.qd_rad_s(j) = a_d * dev + a * f.d1 * omega;
      m.qdd_rad_s2(j) = a_dd * dev + 2.0 * a_d * f.d1 * omega + a * f.d2 * omega * omega;
    };
    if (hip_locked_) {
      m.q_rad(hip) = hip_locked_rad_;
    } else {
      play(hip_, hip);
    }
    play(knee_, knee);
  }
  return m;
}

}  // namespace exo::sim
