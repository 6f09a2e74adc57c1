#pragma once
/// Gait phase estimation from foot switches: coupled oscillators (Eq. 12-13), smooth phase
/// resetting at heel strike (Eq. 14), per-step frequency adaptation (Eq. 15) and the amplitude
/// of the canonical system (Eq. 19). Called once per SensorFrame (1 kHz) by exo_gait_phase.
///
/// Phase convention (the paper's, Section 3.3). The gait cycle is referenced to the left leg:
/// the left leg's joints have phase 0 at the left heel strike, and the right leg is then at pi.
/// Half a cycle later, at the right heel strike, the right leg is at 0 (2 pi) and the left at pi.
/// So each leg is at phase 0 at its OWN heel strike, and the paper's "right heel strike: pi" is
/// the reference (left-leg) phase at that event. A knee leads its hip by `knee_phase_bias_rad`.
///
/// Smooth reset (replacing the Dirac delta of Eq. 14). At an accepted heel strike the estimator
/// computes, per joint, the phase error e_i = wrap(target_i - phi_i) in [-pi, pi), where target_i
/// is the phase joint i should have now (its heel-strike phase advanced by omega times the time
/// since the switch edge, so the debounce delay is accounted for). The error is not applied as a
/// step: it is absorbed by an extra rate u_i in Eq. 12 produced by a critically damped second-
/// order filter of time constant `reset.time_constant_s` (u_i starts at its current value, so the
/// phase rate is continuous too), and u_i is clamped to +-`reset.max_rate_fraction` * omega. The
/// phase is therefore continuous, its rate stays within [(1 - f) omega, (1 + f) omega] plus the
/// coupling term, and it never runs backwards (f < 1). The filter does not overshoot.
///
/// Frequency (Eq. 15). Each accepted heel strike of a foot whose previous heel strike is known
/// gives a stride period T (same foot); T outside [min_period_s, max_period_s] is rejected and
/// counted. Otherwise omega_{n+1} = omega_n + K (2 pi / T - omega_n); the first stride after
/// standing replaces omega outright (the stored value may be from another walk).
///
/// Events and state (GaitState of gait_phase.idl):
///  * heel and toe contacts are debounced (`contacts.debounce_s`); reverted flickers count as
///    chatter events. A heel strike is the debounced heel contact closing.
///  * a heel strike sooner than `min_period_s` after the same foot's last one is rejected outright
///    (a bounce or a glitch): no reset, no step, counted as a rejected period.
///  * missed heel strike: a foot that has lifted off (heel or toe opened) since its last heel
///    strike and is overdue by `events.miss_tolerance` times the stride period is counted as
///    missed; the estimator keeps free-running on omega, state becomes `lost` until that foot
///    strikes again, and the stride spanning the miss is not used for Eq. 15 - unless the other
///    foot struck exactly once in between: then it was one stride, longer than omega predicted
///    (the pilot slowed down by more than the tolerance, or omega started too high), the misses
///    were false alarms, and the measured period replaces omega outright. Without this the
///    estimator could never leave `lost`: every stride overdue, so never measured.
///  * standing: no accepted heel strike for `events.stop_timeout_s`. The amplitude target r0
///    becomes 0, so r decays by Eq. 19, and the phase speed decays with time constant
///    `amplitude.standing_phase_decay_s` (phase comes to rest; nothing jumps). `omega_rad_s`
///    (the common oscillator rate, what GaitPhase carries and the RMPs use as 1/tau) decays with
///    it; the Eq. 15 estimate is kept (`omega_estimate_rad_s`) for the next start.
///  * walking: after `events.start_steps` accepted heel strikes each within the stop timeout of
///    the previous one. The first heel strike already restarts the phase at full speed (r is
///    still near 0 then); r0 is restored only when walking is confirmed.
///  * the amplitude r_i follows tau r_dot = -mu (r - r0) (Eq. 19) with r0 per joint when walking
///    or lost, 0 when standing. The step counter n counts accepted heel strikes of both feet.
///
/// Integration uses the actual time between frame stamps (sub-stepped at 2 ms for gaps); a stamp
/// that does not increase is counted and the frame is ignored.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "config/config.hpp"
#include "core/joints.hpp"
#include "gait/debouncer.hpp"
#include "gait/oscillators.hpp"

namespace exo::gait {

/// Gait state; numeric values match enum GaitState of idl/types_common.idl.
enum class GaitState : std::uint8_t { kStanding = 0, kWalking = 1, kLost = 2 };

/// Settings of the phase estimator. Not real-time: read in configure().
struct PhaseEstimatorConfig {
  // coupling (Eq. 12-13)
  double kappa = 1.0;                ///< coupling strength kappa [1/s]
  double knee_phase_bias_rad = 0.0;  ///< knee phase lead over the hip of its leg [rad]
  // smooth reset (Eq. 14)
  double reset_time_constant_s = 0.03;   ///< time constant of the critically damped correction [s]
  double reset_max_rate_fraction = 0.6;  ///< max correction rate as a fraction of omega, in (0, 1)
  // frequency (Eq. 15)
  double nominal_period_s = 1.2;  ///< stride period assumed before the first measurement [s]
  double frequency_gain = 0.8;    ///< K of Eq. 15, in (0, 1]
  double min_period_s = 0.6;      ///< shortest plausible stride period [s]
  double max_period_s = 2.0;      ///< longest plausible stride period [s]
  // contacts
  double debounce_s = 0.015;  ///< hold time of the foot-switch debouncer [s]
  // events
  double miss_tolerance = 0.35;  ///< overdue fraction of a stride before a miss, (0, 1)
  double stop_timeout_s = 2.0;   ///< no heel strike for this long -> standing [s]
  int start_steps = 2;           ///< heel strikes that confirm walking, >= 1
  // canonical system (Eq. 19)
  double amplitude_tau_s = 1.0;                    ///< tau of Eq. 19 [s]
  double amplitude_mu = 4.0;                       ///< mu of Eq. 19 [1]
  JointVector amplitude_r0 = JointVector::Ones();  ///< r0 per joint while walking [1]
  double standing_phase_decay_s = 0.3;  ///< decay time constant of the phase speed when standing

  /// Reads the keys below (all optional, defaults above); throws config::ConfigError naming the
  /// key on a bad value or an inconsistent pair.
  ///   coupling:  {kappa, knee_phase_bias_rad}
  ///   reset:     {time_constant_s, max_rate_fraction}
  ///   frequency: {nominal_period_s, gain, min_period_s, max_period_s}
  ///   contacts:  {debounce_s}
  ///   events:    {miss_tolerance, stop_timeout_s, start_steps}
  ///   amplitude: {tau_s, mu, r0: [4 values], standing_phase_decay_s}
  static PhaseEstimatorConfig from_config(const config::Node& node);

  /// Reason the settings are unusable, or nullopt when they are fine.
  std::optional<std::string> validate() const;
};

/// Foot-switch sample of one SensorFrame.
struct GaitInput {
  std::int64_t stamp_ns = 0;               ///< source_stamp_ns of the frame [ns]
  std::array<bool, kLegs> heel_contact{};  ///< raw heel switch, leg 0 right, 1 left
  std::array<bool, kLegs> toe_contact{};   ///< raw toe switch
};

/// Running totals since construction (for ServiceStatus).
struct GaitCounters {
  std::uint32_t missed_heel_strikes = 0;  ///< expected heel strikes that never came
  std::uint32_t rejected_periods = 0;     ///< stride periods outside [min, max] (incl. bounces)
  std::uint32_t chatter_events = 0;       ///< switch flickers removed by the debouncers
  std::uint32_t bad_stamps = 0;           ///< frames whose stamp did not increase (ignored)
};

/// Result of one update: what GaitPhase carries, plus diagnostics.
struct GaitOutput {
  JointVector phase_rad = JointVector::Zero();         ///< phi_i in [0, 2 pi) [rad]
  JointVector phase_rate_rad_s = JointVector::Zero();  ///< phi_dot_i used this cycle [rad/s]
  double omega_rad_s = 0.0;           ///< common oscillator rate now: the Eq. 15 estimate while
                                      ///< walking or lost, decaying to 0 standing [rad/s]
  double omega_estimate_rad_s = 0.0;  ///< Eq. 15 estimate, kept while standing [rad/s]
  JointVector amplitude = JointVector::Zero();  ///< r_i of Eq. 19 [1]
  std::uint32_t step_count = 0;                 ///< accepted heel strikes n
  std::uint8_t heel_strike_mask = 0;            ///< bit 0 right, bit 1 left: this cycle
  std::uint8_t missed_mask = 0;                 ///< bit per leg: a miss detected this cycle
  bool free_running = false;                    ///< a foot's heel strike is missing
  std::uint8_t contact_mask = 0;                ///< debounced: bit0 R heel, 1 L heel,
                                                ///< 2 R toe, 3 L toe
  GaitState state = GaitState::kStanding;
  GaitCounters counters;
};

/// The phase estimator. Construct in configure(); update() once per frame. See file comment.
class PhaseEstimator {
 public:
  /// Throws std::invalid_argument with the reason when `config.validate()` fails.
  explicit PhaseEstimator(const PhaseEstimatorConfig& config);

  /// One cycle: debounce, integrate Eq. 12 over the time since the previous frame, handle heel
  /// strikes (Eq. 14-15), misses and stop, update Eq. 19. Real-time safe: no allocation, no
  /// exceptions, O(1).
  const GaitOutput& update(const GaitInput& input) noexcept;

  /// Last output.
  const GaitOutput& output() const noexcept { return out_; }
  const PhaseEstimatorConfig& config() const noexcept { return config_; }

 private:
  struct Foot {
    Debouncer heel;
    Debouncer toe;
    bool has_last = false;        // a heel strike of this foot has been accepted
    std::int64_t last_hs_ns = 0;  // edge time of that heel strike
    bool stride_valid = false;    // the next stride may be measured (no stop in between)
    bool lifted = false;          // heel or toe opened since the last heel strike
    int misses = 0;               // misses counted since the last heel strike
    int other_strikes = 0;        // the other foot's accepted heel strikes since this one's last
  };

  void integrate(double dt_s) noexcept;
  void on_heel_strike(std::size_t leg, std::int64_t edge_ns, std::int64_t now_ns) noexcept;
  void check_misses_and_stop(std::int64_t now_ns) noexcept;
  void enter_standing() noexcept;

  PhaseEstimatorConfig config_;
  OscillatorNetwork net_;
  JointVector offsets_;                           // phase of each joint at the left heel strike
  JointVector error_ = JointVector::Zero();       // reset error still to be absorbed [rad]
  JointVector correction_ = JointVector::Zero();  // u_i of the reset filter [rad/s]
  JointVector amplitude_ = JointVector::Zero();
  JointVector last_rate_ = JointVector::Zero();
  double omega_;        // omega_hat [rad/s]
  double speed_ = 0.0;  // phase-speed factor: 1 moving, decays standing
  std::array<Foot, kLegs> feet_;
  bool initialised_ = false;
  std::int64_t last_stamp_ns_ = 0;
  bool have_any_ = false;  // an accepted heel strike since standing
  std::int64_t last_any_ns_ = 0;
  bool first_measurement_ = true;  // next stride measurement replaces omega
  int start_count_ = 0;
  GaitState state_ = GaitState::kStanding;
  std::uint32_t step_count_ = 0;
  GaitCounters counters_;
  GaitOutput out_;
};

}  // namespace exo::gait
