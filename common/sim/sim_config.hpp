#pragma once
/// Configuration of the simulator's physics: exoskeleton and pilot legs, cuffs, the pilot's
/// muscles, drives, sensors, gait profile, seed and rate. Loaded by `SimConfig::from_config`;
/// the shipped defaults and their sources are in deploy/config/sim_physics.yaml and
/// docs/sim_model.md. Not real-time safe (set-up only).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "control/leg_model.hpp"
#include "core/joints.hpp"
#include "sim/gait_profile.hpp"

namespace exo::sim {

/// A value per joint kind; both legs share it.
struct HipKnee {
  double hip = 0.0;
  double knee = 0.0;
  double of(std::size_t joint) const noexcept { return is_hip(joint) ? hip : knee; }
  /// Reads {hip, knee} (each optional, default `base`) within [lo, hi].
  static HipKnee from_config(const config::Node& node, HipKnee base, double lo, double hi);
};

enum class Integrator { kRk4, kSemiImplicitEuler };

/// The pilot's joint drive: a PD-like muscle model around the intended motion.
///   tau_muscle = sat( P_pilot(q) + K (q_int - q) + D (qd_int - qd) + tau_ff, +-limit )
///   tau_ff = M_pilot(q_int) qdd_int + C_pilot(q_int, qd_int) qd_int + friction_pilot(qd_int)
struct MuscleParams {
  HipKnee stiffness_nm_rad{150.0, 100.0};
  HipKnee damping_nms_rad{20.0, 9.0};
  HipKnee torque_limit_nm{120.0, 100.0};
  /// The pilot compensates the weight of its own legs (P_pilot(q) at the actual posture).
  bool gravity_compensation = true;
  /// The pilot's feed-forward of its own leg dynamics along the intended motion.
  bool feedforward = true;
};

/// One cuff: a spring-damper between a point of the exoskeleton segment and the same point of
/// the pilot's segment, `position_m` from the segment's proximal joint.
struct CuffParams {
  double position_m = 0.20;
  double stiffness_n_m = 5000.0;
  double damping_ns_m = 100.0;
};

/// Exoskeleton drives: torque saturation, then a first-order response.
struct DriveParams {
  HipKnee torque_limit_nm{80.0, 80.0};
  /// Time constant of the torque response (current loop, gear, ball screw) [s]; 0 = ideal.
  double time_constant_s = 0.002;
};

/// Mechanical end stops, a one-sided stiff spring-damper beyond the range (exo and pilot).
struct JointLimits {
  HipKnee min_deg{-30.0, -3.0};
  HipKnee max_deg{125.0, 130.0};
  double stiffness_nm_rad = 2000.0;
  double damping_nms_rad = 20.0;
};

/// Which segment of the pilot the inclinometer of each leg sits on.
enum class InclinometerSegment { kThigh, kShank };

struct SensorParams {
  /// Encoder resolution: 17-bit absolute encoder on the joint by default [counts/rad].
  double encoder_counts_per_rad = 131072.0 / (2.0 * M_PI);
  /// White noise and constant offset of the cuff force sensors [N].
  double cuff_noise_std_n = 0.5;
  std::array<double, kJoints> cuff_offset_n{1.5, -1.0, 0.8, -1.2};
  /// White noise of the drives' measured torque [N m].
  double torque_noise_std_nm = 0.2;
  double inclinometer_noise_std_rad = 0.0035;
  InclinometerSegment inclinometer_segment = InclinometerSegment::kThigh;
  /// Foot-switch chatter: for this long after a true transition the output toggles at random
  /// [s] ...
  double switch_chatter_s = 0.004;
  /// ... with this probability per simulation step.
  double switch_toggle_probability = 0.3;
};

/// A step change of the pilot's cadence (steps per minute) at a given simulator time: from the
/// first heel strike of either leg at or after `at_s` on, the gait periods are drawn around the
/// profile's period divided by `factor` (GaitGenerator::set_cadence_factor). Factors do not
/// compound: each entry sets the factor relative to the profile's own cadence.
struct CadenceChange {
  double at_s = 0.0;    ///< simulator time of the change [s], >= 0
  double factor = 1.0;  ///< cadence / profile cadence, in [0.25, 4]

  /// Reads `key: [{at_s, factor}, ...]` below `parent` (at most 64 entries; empty when the key is
  /// absent), sorted by time. Throws config::ConfigError naming the key.
  static std::vector<CadenceChange> list_from_config(const config::Node& parent,
                                                     const std::string& key);
};

struct SimConfig {
  /// Physics rate: step(dt) integrates in sub-steps of at most 1/rate_hz [Hz], >= 5 kHz.
  double rate_hz = 5000.0;
  Integrator integrator = Integrator::kRk4;
  /// True parameters of the exoskeleton legs (both legs alike).
  control::LegParams exo;
  /// The pilot's legs: Winter's anthropometry for 75 kg, 1.75 m by default.
  control::LegParams pilot = control::LegParams::from_anthropometry(75.0, 1.75);
  MuscleParams muscle;
  CuffParams thigh_cuff{0.20, 5000.0, 100.0};
  CuffParams shank_cuff{0.20, 5000.0, 100.0};
  /// Cuffs strapped on. false: the exoskeleton moves without a pilot (controller tests, "no
  /// pilot"); the pilot still walks, uncoupled, and the interaction force is zero.
  bool cuffs_attached = true;
  DriveParams drive;
  JointLimits limits;
  SensorParams sensors;
  /// Path the profile was loaded from (resolved), for logs.
  std::string profile_path;
  GaitProfile profile;
  /// Harmonics of the Fourier fit of the profile.
  int harmonics = 8;
  /// Cadence changes during the run (`gait.cadence_changes`), sorted by time; empty: the
  /// profile's cadence throughout.
  std::vector<CadenceChange> cadence_changes;
  std::uint64_t seed = 1;

  /// Reads every key of deploy/config/sim_physics.yaml (all optional except gait.profile).
  /// A relative profile path is resolved against the directory of the config file.
  /// The exoskeleton's thigh length is adjusted to the pilot's (as on the real device) unless
  /// given, and then it must match within 1 mm. Throws config::ConfigError naming the key.
  static SimConfig from_config(const config::Node& node);

  /// Checks the invariants a hand-built config must also meet (profile present, cuffs on the
  /// segments, thigh lengths equal, rate >= 5 kHz, harmonics fit the samples). Throws
  /// std::invalid_argument naming the field. Not real-time safe.
  void validate() const;
};

}  // namespace exo::sim
