#pragma once
/// Gait profiles (the pilot's intended motion) and the generator that plays them with seeded
/// step-to-step variability. File format: docs/gait_profiles.md.
///
/// `GaitProfile` is the parsed file (set-up only). `FourierCurve` and `GaitGenerator` hold only
/// fixed-size data after construction; their per-cycle functions are noexcept, allocate nothing
/// and are real-time safe.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "core/joints.hpp"
#include "sim/rng.hpp"

namespace exo::sim {

/// Which legs follow the profile; the others hold the rest pose.
enum class SwingLegs { kBoth, kRight, kLeft };

/// Foot-switch events as fractions of the cycle in the samples' phase (0 = first sample).
struct GaitEvents {
  double heel_strike = 0.0;  ///< heel switch closes; the gait phase is 0 here
  double toe_strike = 0.08;  ///< toe (forefoot) switch closes: foot flat, or first contact
                             ///< before heel strike when the forefoot lands first (descent)
  double heel_off = 0.40;    ///< heel switch opens
  double toe_off = 0.62;     ///< toe switch opens; swing begins
};

/// One gait profile file, parsed and validated. Not real-time safe (holds vectors).
struct GaitProfile {
  std::string name;
  std::string description;
  std::string source;
  /// Mean gait cycle period (heel strike to heel strike of one leg) [s].
  double period_s = 1.1;
  /// Step-to-step standard deviation of the period, as a fraction of the mean.
  double period_std_frac = 0.0;
  /// Cycle-to-cycle standard deviation of the amplitude (about the cycle mean), as a fraction.
  double amplitude_std_frac = 0.0;
  /// Phase of the left leg behind the right one, as a fraction of the cycle.
  double left_phase_offset = 0.5;
  /// Foot-switch events; empty when the feet have no ground contact (seated).
  std::optional<GaitEvents> events;
  SwingLegs swing_legs = SwingLegs::kBoth;
  /// Pose held by a leg that does not swing [deg].
  double rest_hip_deg = 0.0;
  double rest_knee_deg = 5.0;
  /// Hip held at this angle by a support (seated experiment); the hip samples are then unused.
  std::optional<double> hip_locked_deg;
  /// Joint angles over one cycle at N equally spaced phases, the first at phase 0, the last
  /// one step before the cycle closes [deg]. Hip may be empty when the hip is locked.
  std::vector<double> hip_deg;
  std::vector<double> knee_deg;

  /// Reads a profile (keys in docs/gait_profiles.md). Throws config::ConfigError naming the key.
  static GaitProfile from_config(const config::Node& node);
  /// Loads and checks a whole file, rejecting unknown keys. Throws config::ConfigError.
  static GaitProfile load(const std::string& path);

  /// max - min of the hip samples (0 when locked) [deg].
  double hip_range_deg() const;
  /// max - min of the knee samples [deg].
  double knee_range_deg() const;
};

/// A periodic curve as a truncated Fourier series fitted to equally spaced samples (the
/// least-squares fit for uniform samples), so value, first and second derivative are smooth.
class FourierCurve {
 public:
  static constexpr int kMaxHarmonics = 24;

  /// A constant curve.
  explicit FourierCurve(double constant = 0.0) noexcept;
  /// Fits `harmonics` harmonics to the samples (2 * harmonics < samples.size()). Throws
  /// std::invalid_argument otherwise. Not real-time safe.
  FourierCurve(const std::vector<double>& samples, int harmonics);

  struct Value {
    double value;  ///< f(theta)
    double d1;     ///< df/dtheta
    double d2;     ///< d2f/dtheta2
  };
  /// Evaluates at phase theta [rad] by the angle-addition recurrence (one sin/cos call).
  /// Real-time safe.
  Value eval(double theta) const noexcept;
  double mean() const noexcept { return a_[0]; }
  int harmonics() const noexcept { return harmonics_; }

 private:
  int harmonics_ = 0;
  std::array<double, kMaxHarmonics + 1> a_{};
  std::array<double, kMaxHarmonics + 1> b_{};
};

/// The pilot's intended joint motion at one instant (Eq. 2 state and acceleration).
struct IntendedMotion {
  JointVector q_rad = JointVector::Zero();
  JointVector qd_rad_s = JointVector::Zero();
  JointVector qdd_rad_s2 = JointVector::Zero();
};

/// Plays a profile: one gait clock for both legs (the left leg lags by the offset), a new
/// period drawn at every heel strike of either leg (step-to-step), a new amplitude scale drawn
/// per leg at its heel strike and blended in smoothly over that leg's cycle, so the intended
/// position, velocity and acceleration stay continuous.
///   q_int = mean + a(t) (f(theta) - mean),  theta = 2 pi (u + heel_strike),
///   u = phase of the leg since its heel strike in cycles, a(t) = a0 + (a1 - a0) S(u),
///   S(u) = 3u^2 - 2u^3.
class GaitGenerator {
 public:
  /// Fits the curves (not real-time safe) and starts at the right leg's heel strike.
  GaitGenerator(const GaitProfile& profile, int harmonics, std::uint64_t seed);

  /// Back to t = 0 with a new seed. Real-time safe.
  void reset(std::uint64_t seed) noexcept;
  /// Advances the gait clock by dt [s]; draws the variability at heel strikes. Real-time safe.
  void advance(double dt_s) noexcept;

  /// Intended motion of all four joints now. Real-time safe.
  IntendedMotion intended() const noexcept;
  /// Gait phase of one leg: 0 at its heel strike, growing to 2 pi over its cycle [rad].
  double phase_rad(Leg leg) const noexcept;
  /// True contact state (no chatter) of the heel and toe switch of one leg.
  bool heel_contact(Leg leg) const noexcept;
  bool toe_contact(Leg leg) const noexcept;
  /// Heel strikes of one leg since reset (the start counts as the right leg's first).
  std::uint64_t heel_strikes(Leg leg) const noexcept { return strikes_[idx(leg)]; }
  /// Current cycle period [s] (changes step to step).
  double period_s() const noexcept { return period_s_; }
  /// Changes the cadence: from the next heel strike of either leg on, periods are drawn around
  /// the profile's mean period divided by `factor` (1.2: 20 % more steps per minute). The
  /// current step keeps its period, so the gait clock and the intended motion stay continuous.
  /// A factor that is not finite or not in [0.25, 4] is ignored (returns false). reset() goes
  /// back to factor 1. Real-time safe.
  [[nodiscard]] bool set_cadence_factor(double factor) noexcept;
  double cadence_factor() const noexcept { return cadence_factor_; }
  /// Mean period the next steps are drawn around: profile period / cadence factor [s].
  double mean_period_s() const noexcept { return mean_period_s_ / cadence_factor_; }
  bool hip_locked() const noexcept { return hip_locked_; }
  bool has_contacts() const noexcept { return has_contacts_; }
  /// Whether a leg follows the profile (else it holds the rest pose).
  bool swings(Leg leg) const noexcept { return swings_[idx(leg)]; }
  const FourierCurve& hip_curve() const noexcept { return hip_; }
  const FourierCurve& knee_curve() const noexcept { return knee_; }

 private:
  static std::size_t idx(Leg leg) noexcept { return static_cast<std::size_t>(leg); }
  double leg_cycle_fraction(Leg leg) const noexcept;
  void on_heel_strike(Leg leg) noexcept;
  double draw_amplitude() noexcept;
  void draw_period() noexcept;

  FourierCurve hip_;
  FourierCurve knee_;
  // Profile scalars copied out of GaitProfile so that no vector is kept.
  double mean_period_s_;
  double period_std_frac_;
  double amplitude_std_frac_;
  double left_offset_;
  double heel_strike_;
  GaitEvents events_;  // relative to heel strike
  bool has_contacts_;
  bool hip_locked_;
  double hip_locked_rad_;
  double rest_hip_rad_;
  double rest_knee_rad_;
  std::array<bool, kLegs> swings_{};

  Rng rng_;
  double period_s_ = 1.0;
  double cadence_factor_ = 1.0;
  double master_ = 0.0;  // right leg's fraction of its cycle since its heel strike, in [0, 1)
  std::array<double, kLegs> amp_from_{};
  std::array<double, kLegs> amp_to_{};
  std::array<std::uint64_t, kLegs> strikes_{};
};

}  // namespace exo::sim
