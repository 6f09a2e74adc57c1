#include "learner_config.hpp"

#include "trajectory_service.hpp"

#include <optional>

namespace exo::learner {

namespace {

std::string directory_of(const std::string& file) {
  const std::size_t slash = file.rfind('/');
  return slash == std::string::npos ? std::string(".") : file.substr(0, slash);
}

IntentConfig intent_from_config(const config::Node& n) {
  IntentConfig c;
  c.enabled = n.get_or("enabled", c.enabled);
  c.features = spgp::FeatureSet::from_config(n);
  for (std::size_t i = 0; i < c.features.size; ++i) {
    if (c.features.features[i] == spgp::Feature::kPrevVelocity) {
      n.fail("features", "prev_velocity cannot be trained from CycleRecords (no joint velocity)");
    }
  }
  c.window_points = n.get_or_in<std::size_t>("window_points", c.window_points, 10, 100000);
  c.min_points = n.get_or_in<std::size_t>("min_points", c.min_points, 2, 100000);
  if (c.min_points > c.window_points) n.fail("min_points", "must not exceed window_points");
  c.train_every_cycles =
      n.get_or_in<std::size_t>("train_every_cycles", c.train_every_cycles, 1, 1000000);
  if (auto t = n.child_if("training")) c.training = spgp::TrainingOptions::from_config(*t);
  if (c.training.num_inducing > c.min_points) {
    n.fail("min_points", "must be at least training.num_inducing");
  }
  return c;
}

}  // namespace

learning::PolicyLimits limits_of(const motion::MotionConfig& m) {
  learning::PolicyLimits l;
  l.n_shape = static_cast<std::size_t>(m.shape_basis.count);
  l.n_gain = static_cast<std::size_t>(m.gain_basis.count);
  l.shape_max_abs_rad = m.bounds.shape_weight_max_abs;
  l.gain_min_nm_per_rad = m.gains.kp_min_nm_per_rad;
  l.gain_max_nm_per_rad = m.gains.kp_max_nm_per_rad;
  l.initial_gain_nm_per_rad = m.gains.kp_initial_nm_per_rad;
  l.goal_min_rad = m.bounds.goal_min_rad;
  l.goal_max_rad = m.bounds.goal_max_rad;
  return l;
}

LearnerServiceConfig LearnerServiceConfig::from_config(const config::Node& root) {
  LearnerServiceConfig c;
  const std::optional<config::Node> section = root.child_if("learner");
  const config::Node n = section ? *section : config::Document::empty().root();

  // The motion section: the trajectory service's file, or this file's own `motion:`.
  if (n.has("motion_file")) {
    if (root.has("motion")) {
      n.fail("motion_file", "give either a motion: section or learner.motion_file, not both");
    }
    std::string path = n.get<std::string>("motion_file");
    if (!path.empty() && path.front() != '/') path = directory_of(root.file()) + "/" + path;
    config::Document other = [&] {
      try {
        return config::Document::load_file(path);
      } catch (const config::ConfigError& e) {
        n.fail("motion_file", std::string("cannot read: ") + e.what());
      }
    }();
    // Only the motion section is ours; exo_trajectory checks the rest of its file.
    if (auto m = other.root().child_if("motion")) {
      c.motion = motion::MotionConfig::from_config(*m);
    }
    c.motion_source = path + ":motion";
    // The policy exo_trajectory starts with, chosen as it chooses it (same file).
    const std::string start = n.get_or<std::string>("start_policy", "trajectory");
    if (start == "trajectory") {
      try {
        const trajectory::TrajectoryConfig tc =
            trajectory::TrajectoryConfig::from_config(other.root(), {});
        trajectory::StartPolicy sp = trajectory::choose_start_policy(tc, path);
        c.start_policy = sp.policy;
        c.start_source = "exo_trajectory's start policy (" + sp.source + ")";
      } catch (const config::ConfigError& e) {
        n.fail("start_policy",
               std::string("cannot take exo_trajectory's start policy: ") + e.what());
      }
    } else if (start != "flat") {
      n.fail("start_policy", "expected trajectory or flat, got '" + start + "'");
    }
  } else if (n.has("start_policy") && n.get<std::string>("start_policy") != "flat") {
    n.fail("start_policy",
           "'trajectory' needs learner.motion_file (the trajectory service's file)");
  } else if (auto m = root.child_if("motion")) {
    c.motion = motion::MotionConfig::from_config(*m);
    c.motion_source = root.file() + ":motion";
  }

  const std::optional<config::Node> l = n.child_if("learning");
  c.learning = learning::PolicyLearnerConfig::from_config(l ? *l : config::Document::empty().root(),
                                                          limits_of(c.motion));
  c.explore = n.get_or("explore", c.explore);
  if (n.has("initial_goal_rad") && c.start_policy) {
    n.fail("initial_goal_rad", "only with start_policy: flat (the start policy has its goals)");
  }
  if (n.has("initial_goal_rad")) {
    const std::vector<double> g = n.get_list<double>("initial_goal_rad", kJoints, kJoints);
    for (std::size_t j = 0; j < kJoints; ++j) {
      const auto i = static_cast<Eigen::Index>(j);
      if (!(g[j] >= c.motion.bounds.goal_min_rad[i] && g[j] <= c.motion.bounds.goal_max_rad[i])) {
        n.fail("initial_goal_rad", "goal of " + std::string(kJointNames[j]) +
                                       " is outside motion.bounds.goal_min_rad/goal_max_rad");
      }
      c.initial_goal_rad[i] = g[j];
    }
  }
  c.time_structure = n.get_or("time_structure", c.time_structure);
  c.lost_after_cycles = n.get_or_in<std::size_t>("lost_after_cycles", c.lost_after_cycles, 2, 1000);
  c.policy_history = n.get_or_in<std::size_t>("policy_history", c.policy_history, 4, 100000);
  c.checkpoint_file = n.get_or<std::string>("checkpoint_file", c.checkpoint_file);
  c.progress_file = n.get_or<std::string>("progress_file", c.progress_file);
  const std::optional<config::Node> intent = n.child_if("intent");
  c.intent = intent_from_config(intent ? *intent : config::Document::empty().root());
  return c;
}

}  // namespace exo::learner
