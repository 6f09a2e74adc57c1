#pragma once
/// The computing core of exo_trajectory: four RMPs with their gain schedules, the policy double
/// buffer and the cycle recorder, advanced once per GaitPhase sample.
///
/// Per sample, update():
///   1. drops a sample whose seq does not increase (kStale; the last output is returned again);
///   2. guards dt between SensorFrame stamps (check_dt);
///   3. for each leg with a heel strike in the mask: closes its cycle record (the policy that ran
///      it), lets PolicySwitch apply a pending policy, opens the next record with the ids now
///      active: so the heel-strike sample is the first one of the new rollout;
///   4. steps each joint's RMP with that joint's phase, omega, amplitude and its leg's policy,
///      evaluates K_P and K_D (Eq. 24);
///   5. records the sample (q, q_d, intent, force, K_P, qdd_d, phase) into the open cycles.
/// A sample with non-finite phase, omega or amplitude holds the previous output (kInvalidInput),
/// is not recorded and spoils the open cycle records; its heel strikes are ignored.
///
/// The object is large (two resampled cycles, four policy slots, a sample ring): create it once at
/// configure, on the heap. update(), offer_policy() and reset() are real-time safe: noexcept, no
/// allocation, no locks, no system calls. Not thread-safe: all calls from the real-time thread.

#include <array>
#include <cstdint>
#include <vector>

#include "core/joints.hpp"
#include "core/seq.hpp"
#include "motion/cycle_recorder.hpp"
#include "motion/gain_schedule.hpp"
#include "motion/motion_config.hpp"
#include "motion/policy.hpp"
#include "motion/policy_switch.hpp"
#include "motion/rmp.hpp"

namespace exo::motion {

/// Gait state of exo_gait_phase (GaitState of idl/types_common.idl).
enum class GaitState : std::uint8_t { kStanding, kWalking, kLost };

/// One GaitPhase sample (idl/gait_phase.idl).
struct GaitSample {
  std::uint64_t seq = 0;                        ///< seq of the SensorFrame it derives from
  std::int64_t source_stamp_ns = 0;             ///< its source stamp [ns]
  JointVector phase_rad = JointVector::Zero();  ///< phase phi_i per joint [rad]
  double omega_rad_s = 0.0;                     ///< gait frequency omega [rad/s]
  JointVector amplitude = JointVector::Ones();  ///< amplitude r_i per joint [1]
  std::uint8_t heel_strike_mask = 0;            ///< bit 0 right, bit 1 left
  GaitState state = GaitState::kStanding;
};

/// What the cycle record stores besides the RMP outputs: the latest SensorFrame and
/// IntentEstimate values of this seq (the service chooses a fallback when the intent is missing).
struct MeasuredSample {
  JointVector q_rad = JointVector::Zero();         ///< measured angle [rad]
  JointVector q_intent_rad = JointVector::Zero();  ///< intended angle [rad]
  JointVector cuff_force_n = JointVector::Zero();  ///< interaction force [N]
};

/// Result of one update().
enum class UpdateStatus : std::uint8_t {
  kOk,           ///< integrated over the sample's dt (possibly clamped, see counters)
  kStale,        ///< seq not greater than the last one: nothing done, last output repeated
  kInvalidInput  ///< non-finite phase, omega or amplitude: output held
};

/// One DesiredTrajectory sample (idl/desired_trajectory.idl) plus per-leg bookkeeping.
struct DesiredSample {
  std::uint64_t seq = 0;
  std::int64_t source_stamp_ns = 0;
  JointVector q_d_rad = JointVector::Zero();          ///< [rad]
  JointVector qd_d_rad_s = JointVector::Zero();       ///< [rad/s]
  JointVector qdd_d_rad_s2 = JointVector::Zero();     ///< [rad/s^2]
  JointVector kp_nm_per_rad = JointVector::Zero();    ///< [N m/rad]
  JointVector kd_nm_s_per_rad = JointVector::Zero();  ///< [N m s/rad]
  std::array<std::uint32_t, kLegs> policy_id{};       ///< policy each leg ran in this sample
  std::array<std::uint32_t, kLegs> rollout_id{};      ///< rollout each leg ran in this sample
  std::uint8_t cycle_complete_mask = 0;  ///< bit per leg: completed_cycle(leg) was just filled
  UpdateStatus status = UpdateStatus::kOk;
};

/// Event counters for ServiceStatus; they only increase.
struct GeneratorCounters {
  std::uint64_t samples = 0;            ///< updates that produced a new output
  std::uint64_t stale_samples = 0;      ///< seq repeated or back by at most kSeqRestartGap
  std::uint64_t seq_restarts = 0;       ///< seq back by more: the count restarted, taken
  std::uint64_t invalid_inputs = 0;     ///< non-finite phase, omega or amplitude
  std::uint64_t dt_nonpositive = 0;     ///< stamp not advancing (after the first sample)
  std::uint64_t dt_clamped = 0;         ///< gap above max_dt_s
  std::uint64_t nonfinite_results = 0;  ///< an RMP step gave a non-finite state (held)
  std::uint64_t gain_clamped = 0;       ///< joint-samples whose K_P schedule was clamped
  std::uint64_t policies_accepted = 0;
  std::uint64_t policies_rejected = 0;
  std::uint64_t policies_applied = 0;     ///< leg switches to a pending policy
  std::uint64_t policies_superseded = 0;  ///< pending leg slots replaced before they ran
  std::uint64_t rollouts_reverted = 0;    ///< legs returned to the mean after a rollout
  std::uint64_t cycles_completed = 0;     ///< cycle records ready to publish
  std::uint64_t cycles_discarded = 0;     ///< closed cycles not published (any reason)
  std::uint64_t missing_samples = 0;      ///< seq gaps inside completed cycles
  std::uint64_t recorder_overflow_samples = 0;
};

class TrajectoryGenerator {
 public:
  /// Sizes everything from `config` (validated) and starts both legs on `initial`. Throws
  /// std::invalid_argument when the configuration or the initial policy is invalid (set-up only).
  TrajectoryGenerator(const MotionConfig& config, const Policy& initial);

  /// Restarts the RMPs at the measured state (q [rad], qd [rad/s]) with the goals of the active
  /// policies, forgets the last stamp (the next sample is not integrated) and spoils the open
  /// cycle records (they are discarded at their end). Until the next valid sample the output is a
  /// soft hold: q_d = q, K_P = K_min. Call at activation, before the first update(). Real-time
  /// safe.
  void reset(const JointVector& q_rad, const JointVector& qd_rad_s) noexcept;

  /// Validates a policy from the learner and, when valid, queues it for each leg's next heel
  /// strike; the previous one keeps running meanwhile. A rejected policy changes nothing.
  /// Real-time safe.
  PolicyCheck offer_policy(const Policy& policy) noexcept;

  /// One GaitPhase sample. Real-time safe.
  DesiredSample update(const GaitSample& gait, const MeasuredSample& measured) noexcept;

  /// The last completed cycle record of `leg`; filled when the bit of the leg is set in
  /// DesiredSample::cycle_complete_mask, valid until the leg's next heel strike.
  const CycleData& completed_cycle(Leg leg) const noexcept {
    return completed_[static_cast<std::size_t>(leg)];
  }
  /// Outcome of the leg's last closed cycle (why it was discarded, if it was).
  CycleOutcome last_cycle_outcome(Leg leg) const noexcept {
    return last_outcome_[static_cast<std::size_t>(leg)];
  }
  const Policy& active_policy(Leg leg) const noexcept { return switch_.active(leg); }
  bool has_pending_policy(Leg leg) const noexcept { return switch_.has_pending(leg); }
  const GeneratorCounters& counters() const noexcept { return counters_; }
  const Rmp& rmp(std::size_t joint) const noexcept { return rmps_[joint]; }
  const MotionConfig& config() const noexcept { return config_; }

 private:
  void on_heel_strike(Leg leg, std::int64_t stamp_ns, std::uint8_t& complete_mask) noexcept;

  MotionConfig config_;
  PolicyValidator validator_;
  PolicySwitch switch_;
  std::vector<Rmp> rmps_;                     // kJoints, sized in the constructor
  std::vector<GainSchedule> gain_schedules_;  // kJoints, sized in the constructor
  CycleRecorder recorder_;
  std::array<CycleData, kLegs> completed_{};
  std::array<CycleOutcome, kLegs> last_outcome_{CycleOutcome::kNoOpenCycle,
                                                CycleOutcome::kNoOpenCycle};
  DesiredSample last_output_{};
  RecordedSample record_{};
  GeneratorCounters counters_{};
  bool has_last_ = false;
  std::uint64_t last_seq_ = 0;
  std::int64_t last_stamp_ns_ = 0;
};

}  // namespace exo::motion
