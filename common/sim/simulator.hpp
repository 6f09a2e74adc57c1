#pragma once
/// Physics core of the exoskeleton simulator: both exoskeleton legs, the pilot's legs and the
/// cuffs between them, the pilot's muscles following a gait profile, the drives and the
/// sensors. No CAN, no DDS: the `exo_sim` service wraps it (calls `step(dt)` at >= 5 kHz on its
/// real-time thread and reads `sensors()` / `truth()`), and tests run it in-process faster than
/// real time. Model and parameter sources: docs/sim_model.md.
///
/// Model (per leg; joints hip, knee; both bodies hang from one fixed hip axis):
///  - Exoskeleton: M_e(q_e) qdd_e + C_e qd_e + P_e + f_e = tau_drive + tau_cuff_e + tau_stop_e
///    (Eq. 2, true parameters).
///  - Pilot:       M_p(q_p) qdd_p + C_p qd_p + P_p + f_p = tau_muscle + tau_cuff_p + tau_stop_p
///  - Cuffs: one on the thigh (hip joint's cuff) and one on the shank (knee joint's cuff), each a
///    2-D spring-damper between the point at distance r on the exoskeleton segment and the point
///    at distance r on the pilot's segment:
///      F = k (x_e - x_p) + d (v_e - v_p)      force of the exoskeleton on the pilot [N]
///      tau_cuff_p = J_p^T F,   tau_cuff_e = -J_e^T F    (equal and opposite)
///    The sensor measures F along the exoskeleton segment's normal in the flexion direction of its
///    joint, so a positive cuff force is the exoskeleton pushing the pilot towards flexion.
///    With equal thigh lengths and equal states the points coincide and F = 0.
///  - Muscles (see MuscleParams): gravity compensation of the pilot's own legs plus a PD pull
///    towards the intended motion plus feed-forward, saturated.
///  - Drives: command -> saturation -> first-order lag -> tau_drive; a disabled drive gives 0.
///  - Seated profiles lock the hip of both bodies (qdd_hip = 0, the knee solved alone).
///  - Cadence changes (SimConfig::cadence_changes) are applied when the simulator time passes
///    their `at_s`; the gait generator uses the new cadence from the next heel strike on.
///  - RK4 (default) or semi-implicit Euler at the configured rate; the drive torque, intended
///    motion and feed-forward are held over one sub-step.
///
/// Thread safety: none; one thread owns a Simulator. Real-time: only the constructor allocates;
/// everything marked noexcept below allocates nothing, takes no lock and makes no system call.

#include <array>
#include <cstdint>

#include "control/leg_model.hpp"
#include "core/joints.hpp"
#include "sim/gait_profile.hpp"
#include "sim/rng.hpp"
#include "sim/sim_config.hpp"

namespace exo::sim {

/// Sensor channels that fault injection can switch off.
enum class SensorKind { kEncoder, kTorque, kCuffForce, kHeelSwitch, kToeSwitch, kInclinometer };

/// Validity flag per sensor; an invalid sensor's output stays at its last valid value.
struct SensorValidity {
  std::array<bool, kJoints> encoder{true, true, true, true};
  std::array<bool, kJoints> torque{true, true, true, true};
  std::array<bool, kJoints> cuff_force{true, true, true, true};
  std::array<bool, kLegs> heel_switch{true, true};
  std::array<bool, kLegs> toe_switch{true, true};
  std::array<bool, kLegs> inclinometer{true, true};
};

/// What the exoskeleton's sensors report (what the CAN devices would send).
struct SensorOutputs {
  double time_s = 0.0;
  /// Joint encoder counts (angle x counts_per_rad, rounded) and the angle they encode.
  std::array<std::int64_t, kJoints> encoder_counts{};
  JointVector q_rad = JointVector::Zero();
  /// Drive's measured torque: applied torque plus noise [N m].
  JointVector torque_nm = JointVector::Zero();
  /// Cuff force of each joint's segment: true normal force plus offset plus noise [N].
  JointVector cuff_force_n = JointVector::Zero();
  /// Foot switches with chatter after each transition (debounce them).
  std::array<bool, kLegs> heel_contact{};
  std::array<bool, kLegs> toe_contact{};
  /// Inclination of the pilot's configured segment from the downward vertical plus noise [rad].
  std::array<double, kLegs> incline_rad{};
  SensorValidity valid;
};

/// The truth behind the sensors, for the ground-truth log and for tests.
struct GroundTruth {
  double time_s = 0.0;
  /// CLOCK_MONOTONIC of this state [ns], set by the exo_sim service so the log can be lined up
  /// with other processes' events; 0 when the simulator runs in-process.
  std::int64_t mono_ns = 0;
  /// SYNC frames the simulated drives have received, set by the exo_sim service (0 in-process):
  /// lines the log up with the CAN cycles.
  std::uint64_t sync_count = 0;
  /// Counter byte of the last of those SYNCs (1..240; 0 when the master sends none).
  std::uint8_t sync_counter = 0;
  /// `sync_count` at the newest SYNC that gave a drive a non-zero torque (0: none; exo_sim).
  std::uint64_t last_torque_sync = 0;
  std::uint64_t step = 0;  ///< sub-steps integrated since reset
  JointVector exo_q_rad = JointVector::Zero();
  JointVector exo_qd_rad_s = JointVector::Zero();
  JointVector pilot_q_rad = JointVector::Zero();
  JointVector pilot_qd_rad_s = JointVector::Zero();
  /// The pilot's intended motion from the gait profile.
  JointVector pilot_intended_q_rad = JointVector::Zero();
  JointVector pilot_intended_qd_rad_s = JointVector::Zero();
  /// Torque command as received, and as applied by the drives after saturation and lag [N m].
  JointVector torque_command_nm = JointVector::Zero();
  JointVector torque_applied_nm = JointVector::Zero();
  /// Normal cuff force per joint's segment, exoskeleton on pilot, + towards flexion [N].
  JointVector interaction_force_n = JointVector::Zero();
  /// Joint torques the cuffs apply to the pilot (J_p^T F); the exoskeleton gets about minus
  /// this [N m].
  JointVector interaction_torque_nm = JointVector::Zero();
  /// Muscle torque of the pilot [N m].
  JointVector muscle_torque_nm = JointVector::Zero();
  /// Gait phase per leg: 0 at its heel strike, 2 pi per cycle [rad].
  std::array<double, kLegs> gait_phase_rad{};
  std::array<bool, kLegs> heel_contact{};
  std::array<bool, kLegs> toe_contact{};
  std::array<std::uint64_t, kLegs> heel_strikes{};
};

class Simulator {
 public:
  /// Validates the config (std::invalid_argument naming the field), fits the gait curves and
  /// starts at t = 0 with exoskeleton and pilot on the intended motion. Not real-time safe.
  explicit Simulator(const SimConfig& config);

  /// Back to t = 0 with the given seed (the config's seed for reset()): both bodies on the
  /// intended motion, torque command and drive torque zero. Keeps the fault-injection state
  /// (sensor validity, disabled drives, cuffs). Real-time safe.
  void reset() noexcept { reset(config_.seed); }
  void reset(std::uint64_t seed) noexcept;

  /// Torque command of the four drives [N m], held until the next call. A non-finite entry is
  /// taken as 0, as a drive would reject it. Real-time safe.
  void set_torque_command(const JointVector& torque_nm) noexcept;
  /// Drive power stage on or off (CiA 402 "operation enabled" or not). Real-time safe.
  void set_drive_enabled(std::size_t joint, bool enabled) noexcept;
  /// Straps the cuffs on (true) or off (false: no interaction force, e.g. a strap comes loose).
  /// Real-time safe.
  void set_cuffs_attached(bool attached) noexcept { cuffs_attached_ = attached; }
  bool cuffs_attached() const noexcept { return cuffs_attached_; }
  /// Fault injection: a sensor drops out (false) or comes back (true). Returns false for an
  /// index out of range. Real-time safe.
  [[nodiscard]] bool set_sensor_valid(SensorKind kind, std::size_t index, bool valid) noexcept;
  /// Fault injection: the heel switch of `leg` misses its next heel strike. From the next time
  /// that heel truly touches down until it lifts again (one stance) the switch output stays
  /// open, with no chatter; the truth (`GroundTruth::heel_contact`) still shows the contact, and
  /// the toe switch works. Takes effect once; calling it again before that stance changes
  /// nothing. reset() clears a pending miss. Real-time safe.
  void miss_next_heel_strike(Leg leg) noexcept;
  /// Heel strikes the heel switches have hidden so far (per leg, since reset()).
  std::uint64_t hidden_heel_strikes(Leg leg) const noexcept {
    return hidden_strikes_[static_cast<std::size_t>(leg)];
  }

  /// Integrates over dt_s [s] in sub-steps of at most 1/rate_hz, then updates the sensors and
  /// the truth. dt_s <= 0 or non-finite does nothing. Real-time safe.
  void step(double dt_s) noexcept;

  /// Sensor outputs after the last step. Real-time safe.
  const SensorOutputs& sensors() const noexcept { return sensors_; }
  /// Ground truth after the last step. Real-time safe.
  const GroundTruth& truth() const noexcept { return truth_; }
  double time_s() const noexcept { return truth_.time_s; }

  /// Puts both bodies into a given state (tests, experiments); sensors and truth are
  /// recomputed at once. Real-time safe.
  void set_state(const JointVector& exo_q, const JointVector& exo_qd, const JointVector& pilot_q,
                 const JointVector& pilot_qd) noexcept;

  const SimConfig& config() const noexcept { return config_; }
  const control::LegPairModel& exo_model() const noexcept { return exo_; }
  const control::LegPairModel& pilot_model() const noexcept { return pilot_; }
  const GaitGenerator& gait() const noexcept { return gait_; }

 private:
  // State of both bodies: [exo q, exo qd, pilot q, pilot qd].
  using State = Eigen::Matrix<double, 4 * static_cast<int>(kJoints), 1>;

  // Everything the right-hand side computes; the forces are kept for the truth.
  struct Eval {
    State derivative;
    JointVector cuff_normal_n;
    JointVector cuff_torque_pilot_nm;
    JointVector muscle_nm;
  };

  Eval evaluate(const State& x) const noexcept;
  void substep(double h) noexcept;
  void update_intended() noexcept;
  void update_outputs() noexcept;
  void update_switches(double dt_s) noexcept;
  double stop_torque(std::size_t joint, double q, double qd) const noexcept;

  SimConfig config_;
  control::LegPairModel exo_;
  control::LegPairModel pilot_;
  GaitGenerator gait_;
  Rng sensor_rng_;
  Rng switch_rng_;
  double max_substep_s_;

  State x_ = State::Zero();
  // Inputs held over a sub-step.
  IntendedMotion intended_;
  JointVector feedforward_nm_ = JointVector::Zero();
  JointVector command_nm_ = JointVector::Zero();
  JointVector applied_nm_ = JointVector::Zero();
  std::array<bool, kJoints> drive_enabled_{true, true, true, true};
  bool cuffs_attached_ = true;
  // Cached per-joint constants.
  JointVector stop_min_rad_;
  JointVector stop_max_rad_;
  // Foot switches: output state and the end of the current chatter window per switch.
  std::array<bool, 2 * kLegs> switch_true_{};
  std::array<bool, 2 * kLegs> switch_out_{};
  std::array<double, 2 * kLegs> chatter_until_s_{};
  // Missed heel strike (fault injection): pending until the next true heel strike, then the
  // heel output is held open (masked) until the true heel-off.
  std::array<bool, kLegs> heel_miss_pending_{};
  std::array<bool, kLegs> heel_masked_{};
  std::array<std::uint64_t, kLegs> hidden_strikes_{};
  // Next entry of config_.cadence_changes to apply.
  std::size_t next_cadence_change_ = 0;

  SensorOutputs sensors_;
  GroundTruth truth_;
};

}  // namespace exo::sim
