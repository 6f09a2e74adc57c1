#include "distributed.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace exo::experiment {

namespace {

namespace fs = std::filesystem;

YAML::Node load(const std::string& path) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("cannot read " + path + ": " + e.what());
  }
}

void save(const YAML::Node& node, const fs::path& path, const std::string& what) {
  std::ofstream f(path);
  f << "# Written by exo_experiment --distributed: " << what << "\n" << node << "\n";
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

void put_segment(YAML::Node node, const control::SegmentParams& s) {
  node["mass_kg"] = s.mass_kg;
  node["length_m"] = s.length_m;
  node["com_m"] = s.com_m;
  node["inertia_kgm2"] = s.inertia_kgm2;
}

}  // namespace

std::size_t distributed_updates(const Scenario& scenario) {
  std::size_t legs = 0;
  for (std::size_t leg = 0; leg < kLegs; ++leg) {
    const auto& learned = scenario.learner.learning.layout.learned;
    if (learned[2 * leg] || learned[2 * leg + 1]) ++legs;
  }
  return scenario.updates * legs;
}

void write_service_configs(const Scenario& sc, const RunSpec& spec, const std::string& deployed_dir,
                           const std::string& config_dir, const std::string& out_dir) {
  if (sc.world.phase_source == PhaseSource::kTruth) {
    throw std::invalid_argument(
        "experiment.phase_source: truth has no distributed equivalent (exo_gait_phase estimates "
        "the phase from the foot switches); run this scenario in-process");
  }
  // Absolute paths only: each service resolves a relative one against its own file.
  const fs::path dir = fs::absolute(config_dir).lexically_normal();
  fs::create_directories(dir);
  const auto abs = [](const std::string& p) { return fs::absolute(p).lexically_normal().string(); };
  const std::string profile = abs(sc.profile_path);
  const fs::path out = fs::absolute(out_dir).lexically_normal();
  const std::string deployed = fs::absolute(deployed_dir).string() + "/";
  const std::string what = fs::absolute(sc.file).string();

  // The physics with the run's seed (a top-level key there) and the profile made absolute.
  YAML::Node physics = load(sc.sim_path);
  physics["seed"] = spec.seed;
  physics["gait"]["profile"] = profile;
  save(physics, dir / "sim_physics.yaml", what);
  YAML::Node sim = load(deployed + "sim.yaml");
  sim["sim"]["physics_file"] = (dir / "sim_physics.yaml").string();
  sim["sim"]["frame_map"] = deployed + "frame_map.yaml";
  sim["sim"]["profile"] = profile;
  sim["sim"]["ground_truth_csv"] = (out / "sim_truth.csv").string();
  save(sim, dir / "sim.yaml", what);

  YAML::Node can_io = load(deployed + "can_io.yaml");
  can_io["can_io"]["frame_map"] = deployed + "frame_map.yaml";
  save(can_io, dir / "can_io.yaml", what);

  save(load(sc.gait_path), dir / "gait_phase.yaml", what);

  YAML::Node traj = load(sc.trajectory_path);
  traj["trajectory"]["policy_dir"] = "";  // never a pilot's saved policy
  traj["trajectory"]["default_policy"] = YAML::Node(YAML::NodeType::Map);
  traj["trajectory"]["default_policy"]["profile"] = profile;
  save(traj, dir / "trajectory.yaml", what);

  YAML::Node imp = load(sc.impedance_path);
  imp["control"]["controller"] =
      sc.world.control.controller == control::ControlMode::kSac ? "sac" : "impedance";
  // The controller's model as the in-process runs use it (the file's, times the mass error).
  put_segment(imp["control"]["model"]["thigh"], sc.world.control.model.thigh);
  put_segment(imp["control"]["model"]["shank"], sc.world.control.model.shank);
  save(imp, dir / "impedance.yaml", what);

  YAML::Node le = load(sc.learner_path);
  YAML::Node l = le["learner"];
  l["motion_file"] = (dir / "trajectory.yaml").string();
  l["start_policy"] = "trajectory";
  l["checkpoint_file"] = (out / "learner_state" / "checkpoint.txt").string();
  l["progress_file"] = (out / "progress.jsonl").string();
  YAML::Node learning = l["learning"];
  learning["shape_gain"]["algorithm"] = std::string(learning::algorithm_name(spec.algorithm));
  learning["shape_gain"]["rollouts_per_update"] =
      sc.learner.learning.shape_gain.options.rollouts_per_update;
  learning["sigma"] = std::sqrt(spec.lambda);
  learning["seed"] = spec.seed;
  learning["learn_goal"] = sc.learner.learning.learn_goal;
  YAML::Node joints(YAML::NodeType::Sequence);
  for (std::size_t j = 0; j < kJoints; ++j) {
    if (sc.learner.learning.layout.learned[j]) joints.push_back(std::string(kJointNames[j]));
  }
  learning["joints"] = joints;
  save(le, dir / "learner.yaml", what);
}

}  // namespace exo::experiment
