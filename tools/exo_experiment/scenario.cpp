#include "scenario.hpp"

#include <cmath>
#include <optional>

#include "control/control_config.hpp"
#include "gait/phase_estimator.hpp"
#include "sim/sim_config.hpp"
#include "trajectory_service.hpp"

namespace exo::experiment {

namespace {

// One section of another YAML file, read whole (unknown keys refused there too).
template <typename F>
std::string with_file(const config::Node& node, const std::string& key, const std::string& fallback,
                      F&& use) {
  const std::string path = config::resolve_path(node, node.get_or<std::string>(key, fallback));
  config::Document doc = config::Document::load_file(path);
  use(doc.root(), path);
  return path;
}

std::optional<std::size_t> joint_index(const std::string& name) {
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (kJointNames[j] == name) return j;
  }
  return std::nullopt;
}

}  // namespace

void Scenario::apply_mass_error(control::LegParams& model, double error) {
  for (control::SegmentParams* seg : {&model.thigh, &model.shank}) {
    seg->mass_kg *= 1.0 + error;
    seg->inertia_kgm2 *= 1.0 + error;
  }
}

Scenario Scenario::from_config(const config::Node& root) {
  Scenario s;
  s.file = root.file();
  // A scenario file is `experiment:` (and the common sections, read by now): any other key is
  // most likely it misspelt, and the error names that key rather than the missing section.
  if (!root.has("experiment")) {
    if (const std::string other = root.first_unread_key(); !other.empty())
      root.fail(other, "unknown key (and 'experiment' is required and missing)");
  }
  const config::Node e = root.child("experiment");
  s.name = e.get_or<std::string>("name", s.name);
  const std::string profile = config::resolve_path(e, e.get<std::string>("profile"));

  s.profile_path = profile;
  s.sim_path = with_file(
      e, "sim_file", "../config/sim_physics.yaml",
      [&](const config::Node& n, auto&) { s.world.sim = sim::SimConfig::from_config(n); });
  s.world.sim.profile = sim::GaitProfile::load(profile);
  s.world.sim.profile_path = profile;
  s.gait_path =
      with_file(e, "gait_file", "../config/gait_phase.yaml", [&](const config::Node& n, auto&) {
        s.world.gait = gait::PhaseEstimatorConfig::from_config(n.child("gait_phase"));
      });
  std::string trajectory_path;
  trajectory::TrajectoryConfig traj;
  s.trajectory_path = with_file(e, "trajectory_file", "../config/trajectory.yaml",
                                [&](const config::Node& n, const std::string& path) {
                                  traj = trajectory::TrajectoryConfig::from_config(n, {});
                                  trajectory_path = path;
                                });
  traj.policy_dir.clear();  // never a pilot's saved policy
  traj.default_policy_file.clear();
  traj.default_profile = profile;  // the start policy imitates the scenario's gait
  const trajectory::StartPolicy start = trajectory::choose_start_policy(traj, trajectory_path);
  s.world.motion = traj.motion;
  s.start_policy = start.policy;
  s.start_source = start.source;
  s.impedance_path =
      with_file(e, "impedance_file", "../config/impedance.yaml", [&](const config::Node& n, auto&) {
        s.world.control = control::ControlConfig::from_config(n.child("control"));
      });
  s.learner_path =
      with_file(e, "learner_file", "../config/learner.yaml", [&](const config::Node& n, auto&) {
        s.learner = learner::LearnerServiceConfig::from_config(n);
      });
  // The learner must size and bound its proposals exactly as the generator runs them.
  s.learner.motion = s.world.motion;
  s.learner.start_policy = s.start_policy;
  s.learner.start_source = s.start_source;
  s.learner.checkpoint_file.clear();
  s.learner.progress_file.clear();
  s.learner.intent.enabled = false;  // the intent comes from intent_source

  s.world.phase_source = e.get_enum_or<PhaseSource>(
      "phase_source", PhaseSource::kEstimator,
      {{"estimator", PhaseSource::kEstimator}, {"truth", PhaseSource::kTruth}});
  s.world.intent_source = e.get_enum_or<IntentSource>(
      "intent_source", IntentSource::kTruth,
      {{"truth", IntentSource::kTruth}, {"measured", IntentSource::kMeasured}});
  s.world.control.controller = e.get_enum_or<control::ControlMode>(
      "controller", s.world.control.controller,
      {{"impedance", control::ControlMode::kImpedance}, {"sac", control::ControlMode::kSac}});
  s.model_mass_error = e.get_or_in("model_mass_error", 0.0, -0.5, 0.5);
  apply_mass_error(s.world.control.model, s.model_mass_error);
  s.sac_baseline = e.get_or("sac_baseline", s.sac_baseline);

  if (e.has("algorithms")) {
    s.algorithms.clear();
    const auto names = e.get_list<std::string>("algorithms", 1, 8);
    for (std::size_t i = 0; i < names.size(); ++i) {
      const auto a = learning::algorithm_from_name(names[i]);
      if (!a) {
        e.fail("algorithms[" + std::to_string(i) + "]",
               "'" + names[i] +
                   "' is not one of: pi2, pibb, pi2_cmaes_full, efficient_pi2_cmaes, cmaes");
      }
      s.algorithms.push_back(*a);
    }
  }
  if (e.has("lambdas")) {
    s.lambdas = e.get_list<double>("lambdas", 1, 16);
    for (std::size_t i = 0; i < s.lambdas.size(); ++i) {
      if (!(s.lambdas[i] > 0.0 && s.lambdas[i] <= 1e4)) {
        e.fail("lambdas[" + std::to_string(i) + "]", "must be in (0, 10000]");
      }
    }
  }
  if (e.has("joints")) {
    // Which joints learn (the learner's learning.joints), e.g. [right_knee] for Experiment 1.
    const auto names = e.get_list<std::string>("joints", 1, kJoints);
    s.learner.learning.layout.learned = {false, false, false, false};
    for (std::size_t i = 0; i < names.size(); ++i) {
      const auto j = joint_index(names[i]);
      if (!j) e.fail("joints[" + std::to_string(i) + "]", "'" + names[i] + "' is not a joint");
      s.learner.learning.layout.learned[*j] = true;
    }
  }
  s.learner.learning.learn_goal = e.get_or("learn_goal", s.learner.learning.learn_goal);
  s.learner.learning.shape_gain.options.rollouts_per_update = e.get_or_in<std::size_t>(
      "rollouts_per_update", s.learner.learning.shape_gain.options.rollouts_per_update, 0, 100);
  s.first_seed = e.get_or_in<std::uint64_t>("first_seed", s.first_seed, 0, 1'000'000'000);
  s.seeds = e.get_or_in<std::size_t>("seeds", s.seeds, 1, 1000);
  s.updates = e.get_or_in<std::size_t>("updates", s.updates, 1, 10000);
  s.warmup_s = e.get_or_in("warmup_s", s.warmup_s, 0.0, 600.0);
  s.eval_cycles = e.get_or_in<std::size_t>("eval_cycles", s.eval_cycles, 1, 100);
  s.convergence_band = e.get_or_in("convergence_band", s.convergence_band, 1e-4, 1.0);
  return s;
}

Scenario Scenario::load(const std::string& path) {
  config::Document doc = config::Document::load_file(path);
  Scenario s = from_config(doc.root());
  doc.finish();
  return s;
}

}  // namespace exo::experiment
