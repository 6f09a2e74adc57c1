#pragma once
/// The whole closed loop of one exoskeleton in one object, stepped at 1 kHz without DDS and
/// without waiting: the simulated exoskeleton and pilot (sim::Simulator, exo_sim's plant), the
/// gait phase (gait::PhaseEstimator as exo_gait_phase runs it, or the simulator's own phase),
/// the trajectory generator with its policy double buffer and cycle recorder (exo_trajectory's
/// core) and the controller (exo_impedance's core). A World is a value: copying it forks the
/// experiment, which is how a mean policy is evaluated without disturbing the learning run.
///
/// Per step, from the simulator's ground truth, it also measures each leg's current gait cycle
/// (interaction force, tracking error against the pilot's intended motion, hip range): the
/// numbers the paper's Figs. 12-14 report. Deterministic for a given configuration and seed.

#include <array>
#include <cstdint>

#include "control/controller.hpp"
#include "gait/phase_estimator.hpp"
#include "motion/generator.hpp"
#include "sim/simulator.hpp"

namespace exo::experiment {

/// Where the gait phase comes from.
enum class PhaseSource {
  kEstimator,  ///< exo_gait_phase's oscillators from the foot switches (walking profiles)
  kTruth,      ///< the simulator's phase: a seated swing has no foot contacts to estimate from
};

/// Where the intended motion of the cycle record (the via-point reference) comes from.
enum class IntentSource {
  kTruth,     ///< the pilot's intended motion: a perfect SPGP (Eq. 6-11) stand-in
  kMeasured,  ///< the measured angle: exo_gait_phase's fallback before a model exists
};

/// Ground-truth figures of one leg over one gait cycle (heel strike to heel strike).
struct LegCycleMetrics {
  std::uint64_t samples = 0;
  double force_sq_sum = 0.0;             ///< sum over samples and the leg's two cuffs of F^2 [N^2]
  double force_peak_n = 0.0;             ///< largest |F| of the leg's cuffs [N]
  std::array<double, 2> track_sq_sum{};  ///< hip, knee: sum of (q_exo - q_intended)^2 [rad^2]
  double hip_min_rad = 0.0, hip_max_rad = 0.0;
  std::uint32_t policy_id = 0;  ///< policy the leg ran (from the generator)

  double force_rms_n() const;
  double tracking_rms_rad(std::size_t joint_in_leg) const;
  double hip_range_rad() const { return hip_max_rad - hip_min_rad; }
};

struct WorldConfig {
  sim::SimConfig sim;
  gait::PhaseEstimatorConfig gait;
  motion::MotionConfig motion;
  control::ControlConfig control;
  PhaseSource phase_source = PhaseSource::kEstimator;
  IntentSource intent_source = IntentSource::kTruth;
};

class World {
 public:
  /// Throws std::invalid_argument when a part refuses its configuration.
  World(const WorldConfig& config, const motion::Policy& start_policy);

  /// One 1 kHz cycle: plant, phase, trajectory, controller. Returns the generator's
  /// cycle_complete_mask (bit per leg: completed_cycle(leg) was just filled).
  std::uint8_t step();

  motion::PolicyCheck offer(const motion::Policy& policy) {
    return generator_.offer_policy(policy);
  }
  const motion::CycleData& completed_cycle(Leg leg) const {
    return generator_.completed_cycle(leg);
  }
  /// Metrics of the leg's last closed cycle (valid when its bit was set by step()).
  const LegCycleMetrics& closed_metrics(Leg leg) const {
    return closed_[static_cast<std::size_t>(leg)];
  }
  double time_s() const { return plant_.time_s(); }
  const sim::Simulator& plant() const { return plant_; }
  const motion::TrajectoryGenerator& generator() const { return generator_; }

 private:
  void measure(std::uint8_t heel_strike_mask, const motion::DesiredSample& d);

  sim::Simulator plant_;
  gait::PhaseEstimator estimator_;
  motion::TrajectoryGenerator generator_;
  control::Controller controller_;
  PhaseSource phase_source_;
  IntentSource intent_source_;
  std::uint64_t k_ = 0;
  bool started_ = false;
  JointVector q_prev_ = JointVector::Zero();
  std::array<double, kLegs> last_phase_{};
  std::array<LegCycleMetrics, kLegs> open_{}, closed_{};
};

}  // namespace exo::experiment
