#pragma once
/// One learning run of a scenario, in-process: a World walks, exo_learner's RolloutPlanner
/// proposes a rollout per leg cycle and updates after each batch, exactly as the two services
/// do over DDS (same planner, same generator, same cycle records), but one step after the other
/// as fast as the machine goes. After every update the mean policy is evaluated on a copy of the
/// World (the learning run itself is not disturbed): that cost is the learning curve.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "scenario.hpp"

namespace exo::experiment {

/// What one evaluation of a policy measured (averaged over the evaluated cycles).
struct Evaluation {
  double cost = 0.0;  ///< Eq. 26-27 total of the learned legs (sum over legs)
  std::array<double, kLegs> force_rms_n{};
  std::array<double, kLegs> force_peak_n{};
  std::array<double, kJoints> tracking_rms_rad{};
  std::array<double, kLegs> hip_range_rad{};
  std::array<double, kJoints> mean_kp_nm_per_rad{};  ///< K_P averaged over the cycle
  std::size_t cycles = 0;                            ///< cycles per learned leg that went into it
};

/// One row of the learning curve: after update `update` (0 = before learning).
struct CurveRow {
  std::size_t update = 0;
  double sim_time_s = 0.0;
  Evaluation mean;           ///< the mean policy, evaluated on a copy
  double batch_cost = 0.0;   ///< average cost of the batch's rollouts (NaN before learning)
  double best_cost = 0.0;    ///< cheapest rollout so far
  double sigma = 0.0;        ///< step size after the update
  double exploration = 0.0;  ///< lambda_t: exploration variance relative to the configured one
};

struct RunSpec {
  learning::Algorithm algorithm = learning::Algorithm::kEfficientPi2Cmaes;
  double lambda = 1.0;
  std::uint64_t seed = 1;
};

/// The gain schedule K_P(phase) of a joint over one resampled cycle (for Fig. 11).
struct GainSchedule {
  std::array<std::vector<double>, kJoints> phase_rad;  ///< the leg's phase, ascending
  std::array<std::vector<double>, kJoints> kp_nm_per_rad;
};

struct RunResult {
  RunSpec spec;
  std::vector<CurveRow> curve;
  std::size_t converged_at = 0;  ///< update from which the cost stays in the band
  bool converged = false;
  GainSchedule initial_gains, final_gains;  ///< of the evaluated mean cycles of leg 0/1
  double wall_s = 0.0;
  double sim_s = 0.0;
  std::uint64_t records_discarded = 0;  ///< planner discards (unknown policy, mismatch, stale)
  bool interrupted = false;
};

/// Called after each update (and once before learning) with the run's progress.
using Progress = std::function<void(const RunSpec&, std::size_t update, std::size_t of)>;

/// Runs one (algorithm, lambda, seed). `stop` is polled every step (SIGINT): the result then
/// holds what was done and `interrupted`. Throws std::invalid_argument on a configuration the
/// parts refuse.
RunResult run_learning(const Scenario& scenario, const RunSpec& spec, const std::atomic<bool>& stop,
                       const Progress& progress = {});

/// A controller on the start policy for `scenario.eval_cycles` cycles of both legs after the
/// warm-up (e.g. SAC: the generator still runs and records cycles, SAC ignores its trajectory).
/// Same plant, seed and controller model as the learning runs. cost is 0.
Evaluation evaluate_controller(const Scenario& scenario, control::ControlMode mode,
                               std::uint64_t seed);

/// Evaluates `policy` on a copy of `world` for `cycles` cycles of each leg in `legs` (bit per
/// leg) after it took effect; the cost with `cost_of(leg, cycle)`.
Evaluation evaluate(const World& world, const motion::Policy& policy, std::uint8_t legs,
                    std::size_t cycles,
                    const std::function<double(std::size_t, const learning::GaitCycle&)>& cost_of,
                    GainSchedule* gains = nullptr);

/// The cycle record as the learner takes it (what exo_learner builds from a CycleRecord).
learning::GaitCycle to_gait_cycle(const motion::CycleData& c);

/// First update from which every later cost stays within `band` (relative) of the final cost,
/// the median of the last (up to) 5 rows. nullopt when not even the last row is in the band.
std::optional<std::size_t> convergence_update(const std::vector<CurveRow>& curve, double band);

}  // namespace exo::experiment
