// exo_experiment's in-process learning runs: a short run of the paper's one-knee experiment
// learns (the mean policy's cost and the interaction force fall against the start policy), runs
// are deterministic per seed, the convergence rule, and scenario errors that name the key.

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "control/control_config.hpp"
#include "distributed.hpp"
#include "run.hpp"
#include "scenario.hpp"
#include "trajectory_service.hpp"

namespace exo::experiment {
namespace {

const std::string kScenarios = std::string(EXO_SOURCE_DIR) + "/deploy/experiments/";

Scenario knee_swing(std::size_t updates) {
  Scenario s = Scenario::load(kScenarios + "knee_swing.yaml");
  s.updates = updates;
  return s;
}

TEST(InProcessExperiment, ShortKneeSwingRunLowersTheCostAndTheInteractionForce) {
  const Scenario s = knee_swing(6);
  const std::atomic<bool> stop{false};
  const RunResult r = run_learning(s, {learning::Algorithm::kEfficientPi2Cmaes, 1.0, 1}, stop);
  ASSERT_EQ(r.curve.size(), 7u);  // before learning + one row per update
  const Evaluation& before = r.curve.front().mean;
  const Evaluation& after = r.curve.back().mean;
  std::printf(
      "cost %.3f -> %.3f, right-leg RMS interaction force %.3f -> %.3f N, sim %.0f s in %.1f s\n",
      before.cost, after.cost, before.force_rms_n[0], after.force_rms_n[0], r.sim_s, r.wall_s);
  EXPECT_LT(after.cost, 0.9 * before.cost) << "the mean policy's cost did not fall";
  EXPECT_LT(after.force_rms_n[0], 0.8 * before.force_rms_n[0])
      << "the interaction force of the learned leg did not decrease";
  // The learned knee's stiffness went down from the start policy's 50 N m/rad, never below the
  // lower bound of 10.
  EXPECT_LT(after.mean_kp_nm_per_rad[1], before.mean_kp_nm_per_rad[1]);
  for (double kp : r.final_gains.kp_nm_per_rad[1]) EXPECT_GE(kp, 10.0 - 1e-9);
  EXPECT_FALSE(r.interrupted);
}

// exo_trajectory's start policy (imitation of the profile) follows the pilot on every walking
// profile: the impedance controller on it tracks the pilot's intended knee angle within a few
// degrees and pushes no harder than SAC does. (Stair descent, whose heel strikes at 8 % of the
// profile's cycle, once ran 0.5 rad out of phase: 0.18 rad RMS, 40 N against SAC's 7 N.)
TEST(InProcessExperiment, TheImitatedStartPolicyFollowsThePilotOnEveryWalkingProfile) {
  for (const char* name : {"flat_walking", "stair_ascent", "stair_descent"}) {
    Scenario s = Scenario::load(kScenarios + name + ".yaml");
    s.eval_cycles = 2;
    const Evaluation imp = evaluate_controller(s, control::ControlMode::kImpedance, 1);
    const Evaluation sac = evaluate_controller(s, control::ControlMode::kSac, 1);
    for (std::size_t leg = 0; leg < kLegs; ++leg) {
      EXPECT_LT(imp.tracking_rms_rad[2 * leg + 1], 0.06) << name << " leg " << leg;
      EXPECT_LT(imp.force_rms_n[leg], 1.2 * sac.force_rms_n[leg]) << name << " leg " << leg;
    }
  }
}

TEST(InProcessExperiment, SameSeedGivesTheSameRunAndAnotherSeedAnother) {
  const Scenario s = knee_swing(2);
  const std::atomic<bool> stop{false};
  const RunSpec spec{learning::Algorithm::kPi2, 10.0, 7};
  const RunResult a = run_learning(s, spec, stop);
  const RunResult b = run_learning(s, spec, stop);
  ASSERT_EQ(a.curve.size(), b.curve.size());
  for (std::size_t i = 0; i < a.curve.size(); ++i) {
    EXPECT_EQ(a.curve[i].mean.cost, b.curve[i].mean.cost) << "row " << i;
    EXPECT_EQ(a.curve[i].mean.force_rms_n[0], b.curve[i].mean.force_rms_n[0]) << "row " << i;
    EXPECT_EQ(a.curve[i].sim_time_s, b.curve[i].sim_time_s) << "row " << i;
  }
  const RunResult c = run_learning(s, {learning::Algorithm::kPi2, 10.0, 8}, stop);
  EXPECT_NE(a.curve.back().mean.cost, c.curve.back().mean.cost);
}

TEST(InProcessExperiment, AStopRequestEndsTheRunMarkedInterrupted) {
  const Scenario s = knee_swing(40);
  const std::atomic<bool> stop{true};
  const RunResult r = run_learning(s, {learning::Algorithm::kPibb, 1.0, 1}, stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.curve.size(), 1u);  // only the evaluation before learning
}

// --distributed writes the services' files from the scenario: each parses with the service's
// own parser and carries the run's settings (exo_learner's algorithm, sigma = sqrt(lambda),
// seed, joints; exo_trajectory's start profile; exo_impedance's controller and model error).
TEST(DistributedConfig, ServiceFilesCarryTheScenarioAndParseWithTheServicesParsers) {
  Scenario s = Scenario::load(kScenarios + "flat_walking.yaml");
  s.world.control.controller = control::ControlMode::kSac;
  Scenario::apply_mass_error(s.world.control.model, -0.2);
  const std::string dir = ::testing::TempDir() + "exo_distributed_config";
  write_service_configs(s, {learning::Algorithm::kPibb, 9.0, 42}, EXO_SOURCE_DIR "/deploy/config",
                        dir + "/config", dir);
  config::Document le = config::Document::load_file(dir + "/config/learner.yaml");
  const learner::LearnerServiceConfig lc = learner::LearnerServiceConfig::from_config(le.root());
  EXPECT_EQ(lc.learning.shape_gain.algorithm, learning::Algorithm::kPibb);
  EXPECT_DOUBLE_EQ(lc.learning.sigma, 3.0);
  EXPECT_EQ(lc.learning.seed, 42u);
  EXPECT_EQ(lc.progress_file, dir + "/progress.jsonl");
  for (std::size_t j = 0; j < kJoints; ++j) EXPECT_TRUE(lc.learning.layout.learned[j]) << j;
  config::Document imp = config::Document::load_file(dir + "/config/impedance.yaml");
  const control::ControlConfig cc =
      control::ControlConfig::from_config(imp.root().child("control"));
  EXPECT_EQ(cc.controller, control::ControlMode::kSac);
  EXPECT_NEAR(cc.model.thigh.mass_kg, s.world.control.model.thigh.mass_kg, 1e-12);
  config::Document tr = config::Document::load_file(dir + "/config/trajectory.yaml");
  const trajectory::TrajectoryConfig tc = trajectory::TrajectoryConfig::from_config(tr.root(), {});
  EXPECT_EQ(tc.default_profile, std::filesystem::absolute(s.profile_path).lexically_normal());
  EXPECT_TRUE(tc.policy_dir.empty());
  // The seated swing has no distributed equivalent (its phase is the simulator's).
  EXPECT_THROW(write_service_configs(knee_swing(1), {}, EXO_SOURCE_DIR "/deploy/config",
                                     dir + "/config2", dir),
               std::invalid_argument);
  std::filesystem::remove_all(dir);
}

CurveRow row(std::size_t update, double cost) {
  CurveRow r;
  r.update = update;
  r.mean.cost = cost;
  return r;
}

TEST(Convergence, FirstUpdateFromWhichTheCostStaysInTheBandOfTheFinalCost) {
  // Final cost: median of the last five (1.0); band 5 %.
  std::vector<CurveRow> c = {row(0, 10),  row(1, 5),    row(2, 1.2),  row(3, 1.04),
                             row(4, 1.0), row(5, 0.97), row(6, 1.01), row(7, 1.0)};
  EXPECT_EQ(convergence_update(c, 0.05), 3u);
  c[5].mean.cost = 1.3;  // a relapse: converged only after it
  EXPECT_EQ(convergence_update(c, 0.05), 6u);
  EXPECT_FALSE(convergence_update({}, 0.05).has_value());
}

TEST(Scenario, BadValuesAreRefusedNamingTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"  lambdas: [1, -10]\n", "experiment.lambdas[1]"},
      {"  algorithms: [pi2, pi3]\n", "experiment.algorithms[1]"},
      {"  joints: [right_ankle]\n", "experiment.joints[0]"},
      {"  phase_source: guess\n", "experiment.phase_source"},
      {"  seeds: 0\n", "experiment.seeds"},
      {"  updtes: 4\n", "experiment.updtes"},
  };
  const std::string path = ::testing::TempDir() + "exo_bad_scenario.yaml";
  for (const auto& [line, key] : cases) {
    std::ofstream(path) << "experiment:\n  profile: " << EXO_SOURCE_DIR
                        << "/deploy/profiles/seated_knee_swing.yaml\n  trajectory_file: "
                        << kScenarios
                        << "knee_swing_trajectory.yaml\n  learner_file: " << kScenarios
                        << "knee_swing_learner.yaml\n";
    for (const char* f :
         {"sim_file: sim_physics", "gait_file: gait_phase", "impedance_file: impedance"}) {
      const std::string kv = f;
      const auto colon = kv.find(':');
      std::ofstream(path, std::ios::app) << "  " << kv.substr(0, colon + 1) << ' ' << EXO_SOURCE_DIR
                                         << "/deploy/config/" << kv.substr(colon + 2) << ".yaml\n";
    }
    std::ofstream(path, std::ios::app) << line;
    try {
      (void)Scenario::load(path);
      ADD_FAILURE() << "accepted: " << line;
    } catch (const config::ConfigError& e) {
      EXPECT_EQ(e.key_path(), key) << e.what();
    }
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace exo::experiment
