#pragma once
/// A named experiment as exo_experiment reads it from YAML (`experiment:` section, keys in
/// docs/results.md and `exo_experiment --help`): what to simulate, which learners to compare
/// and how long. Paths are relative to the scenario file. Not real-time; parsed once.

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "control/control_config.hpp"
#include "learner_config.hpp"
#include "learning/updater.hpp"
#include "world.hpp"

namespace exo::experiment {

struct Scenario {
  std::string name = "experiment";
  std::string file;  ///< where it was read
  /// The files it names, resolved (the distributed mode writes the services' files from them).
  std::string profile_path, sim_path, gait_path, trajectory_path, impedance_path, learner_path;
  WorldConfig world;
  learner::LearnerServiceConfig learner;  ///< from learner_file, with the overrides below
  motion::Policy start_policy;            ///< exo_trajectory's start policy for the profile
  std::string start_source;
  std::vector<learning::Algorithm> algorithms{learning::Algorithm::kEfficientPi2Cmaes};
  /// Initial exploration magnitudes: the search starts with covariance lambda times the
  /// configured exploration (learner `exploration:`), i.e. sigma = sqrt(lambda).
  std::vector<double> lambdas{1.0};
  std::uint64_t first_seed = 1;
  std::size_t seeds = 1;
  std::size_t updates = 20;     ///< shape/gain updates of each learned leg per run
  double warmup_s = 4.0;        ///< walking on the start policy before learning begins
  std::size_t eval_cycles = 2;  ///< cycles of the mean per evaluation (cost averaged)
  /// Convergence: the first update from which the mean's cost stays within this fraction of
  /// the run's final cost (the median of its last 5 evaluations).
  double convergence_band = 0.05;
  double model_mass_error = 0.0;  ///< relative error of the controller's segment masses
  /// Also evaluate SAC (the baseline of Section 5.2) with the same controller model, per seed.
  bool sac_baseline = false;

  /// Scales the segment masses and inertias of `model` by 1 + error (Section 5.2's model error).
  static void apply_mass_error(control::LegParams& model, double error);

  /// Reads `root` (the whole file: an `experiment:` section). Throws config::ConfigError.
  static Scenario from_config(const config::Node& root);
  /// Loads, parses and checks for unknown keys. Throws config::ConfigError.
  static Scenario load(const std::string& path);
};

}  // namespace exo::experiment
