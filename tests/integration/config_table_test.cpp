// A table of broken configuration files for every executable (issue 10, reliability campaign).
//
// Each row starts from the executable's real configuration (deploy/config/, or the scenario
// deploy/experiments/knee_swing.yaml for exo_experiment; exo_monitor and exo_optimize ship no
// file, so a small valid one stands in), breaks one thing in it (an unknown key, a wrong type,
// an out-of-range value, a bad enum value, a missing required key or file, a file that is not
// YAML, a --config path that does not exist) and runs the executable with --config. Every row
// must give exit code 2 and exactly one line on stderr, `config error: <file>: <key>: ...`,
// naming the broken key (or the file); one line also means the service refused before it
// logged its start, i.e. before any DDS participant existed.
//
// The copy of deploy/ is taken without its `rt:` lines (a row that wrongly started would
// otherwise run SCHED_FIFO with locked memory) and on this test's DDS domain.
// The table (executable, variant, key, first line of stderr) is printed at the end for the
// docs. EXO_CONFIG_TABLE_WRONG_KEY=1 makes every row expect a wrong key: every row must then
// fail, which shows that each one can.

#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "process.hpp"

namespace exo {
namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

constexpr auto kRunTimeout = 5s;  // a refusal takes some 30 ms

constexpr const char* kNotYamlText = "exo: [1, 2\n  this is: not: yaml }\n";
constexpr const char* kMonitorBase =
    "log: {level: info}\ndds: {transport: shm}\nmonitor: {json: false, counters: false}\n";
constexpr const char* kRecordBase =
    "log: {level: info}\ndds: {transport: shm}\nrecord: {out: /tmp/exo_config_table.exorec, "
    "topics: [SensorFrame]}\n";
constexpr const char* kReplayBase =
    "log: {level: info}\ndds: {transport: shm}\nreplay: {in: /tmp/exo_config_table_replay.exorec, "
    "rate: 1.0, delay_s: 1.0}\n";
constexpr const char* kOptimizeBase =
    "algorithm: efficient_pi2_cmaes\nfunction: sphere\nn: 10\nseed: 1\nruns: 1\nsigma: 1.0\n"
    "budget: 1000\ntable1: {d: 1.0}\n";

enum class Kind {
  kEdit,        // replace `find` by `replace` in the base file
  kSideEdit,    // the same in the file `side` that the base names; the base names the copy
  kNotYaml,     // the whole file replaced by text that is not YAML
  kNonexistent  // --config names a file that does not exist
};

struct Row {
  const char* exe;      // executable name (column of the table)
  const char* bin;      // its path
  const char* base;     // file in the copied deploy tree, or an inline base (kMonitorBase ...)
  const char* variant;  // what is broken
  Kind kind;
  const char* find = "";
  const char* replace = "";
  const char* side = "";  // kSideEdit: file in the copied tree (e.g. config/sim_physics.yaml)
  /// What the error line must name: a key path (" <key>: ") or, for file rows, a file name
  /// ("/<file>: "); "" for kNotYaml and kNonexistent (the file the row wrote is expected).
  const char* names = "";
};

bool is_inline(const char* base) {
  return base == kMonitorBase || base == kOptimizeBase || base == kRecordBase ||
         base == kReplayBase;
}

std::vector<Row> table() {
  const char* sim = EXO_SIM_BIN;
  const char* io = EXO_CAN_IO_BIN;
  const char* gait = EXO_GAIT_PHASE_BIN;
  const char* traj = EXO_TRAJECTORY_BIN;
  const char* imp = EXO_IMPEDANCE_BIN;
  const char* learn = EXO_LEARNER_BIN;
  const char* mon = EXO_MONITOR_BIN;
  const char* rec = EXO_RECORD_BIN;
  const char* rep = EXO_REPLAY_BIN;
  const char* expt = EXO_EXPERIMENT_BIN;
  const char* opt = EXO_OPTIMIZE_BIN;
  const char* s = "config/sim.yaml";
  const char* c = "config/can_io.yaml";
  const char* g = "config/gait_phase.yaml";
  const char* t = "config/trajectory.yaml";
  const char* i = "config/impedance.yaml";
  const char* l = "config/learner.yaml";
  const char* e = "experiments/knee_swing.yaml";
  using K = Kind;
  return {
      // exo_sim
      {"exo_sim", sim, s, "unknown key", K::kEdit, "ground_truth_rate_hz: 1000",
       "ground_truth_rtae_hz: 1000", "", "sim.ground_truth_rtae_hz"},
      {"exo_sim", sim, s, "wrong type", K::kEdit, "ground_truth_rate_hz: 1000",
       "ground_truth_rate_hz: fast", "", "sim.ground_truth_rate_hz"},
      {"exo_sim", sim, s, "negative rate", K::kEdit, "ground_truth_rate_hz: 1000",
       "ground_truth_rate_hz: -1000", "", "sim.ground_truth_rate_hz"},
      {"exo_sim", sim, s, "bad enum", K::kEdit,
       "{backend: virtual, virtual: {name: exo_actuators}}",
       "{backend: carrier_pigeon, virtual: {name: exo_actuators}}", "",
       "sim.buses.actuators.backend"},
      {"exo_sim", sim, s, "bad enum in a list", K::kEdit, "faults: []",
       "faults: [{at_s: 30, kind: meteor_strike, node: 2}]", "", "sim.faults[0].kind"},
      {"exo_sim", sim, s, "missing required key", K::kEdit, "faults: []",
       "faults: [{at_s: 30, kind: heartbeat_stop}]", "", "sim.faults[0].node"},
      {"exo_sim", sim, s, "missing file", K::kEdit, "physics_file: sim_physics.yaml",
       "physics_file: no_such_physics.yaml", "", "no_such_physics.yaml"},
      {"exo_sim", sim, s, "physics: rate below 5 kHz", K::kSideEdit, "rate_hz: 5000",
       "rate_hz: -5000", "config/sim_physics.yaml", "physics.rate_hz"},
      {"exo_sim", sim, s, "physics: bad enum", K::kSideEdit, "integrator: rk4",
       "integrator: leapfrog", "config/sim_physics.yaml", "physics.integrator"},
      {"exo_sim", sim, s, "physics: unknown key", K::kSideEdit, "harmonics: 8", "harmonix: 8",
       "config/sim_physics.yaml", "gait.harmonix"},
      {"exo_sim", sim, s, "physics: torque clamp 1e9", K::kSideEdit, "torque_limit_nm: {hip: 80.0",
       "torque_limit_nm: {hip: 1e9", "config/sim_physics.yaml", "exo.drive.torque_limit_nm.hip"},
      {"exo_sim", sim, s, "physics: missing profile", K::kSideEdit,
       "profile: ../profiles/flat_walking.yaml", "profile: ../profiles/no_such_profile.yaml",
       "config/sim_physics.yaml", "no_such_profile.yaml"},
      {"exo_sim", sim, s, "frame map: negative rate", K::kSideEdit, "cycle_rate_hz: 1000",
       "cycle_rate_hz: -1000", "config/frame_map.yaml", "timing.cycle_rate_hz"},
      {"exo_sim", sim, s, "not YAML", K::kNotYaml},
      {"exo_sim", sim, s, "nonexistent --config", K::kNonexistent},

      // exo_can_io
      {"exo_can_io", io, c, "unknown key", K::kEdit, "tpdo_window_us: 600", "tpdo_windw_us: 600",
       "", "can_io.tpdo_windw_us"},
      {"exo_can_io", io, c, "wrong type", K::kEdit, "tpdo_window_us: 600", "tpdo_window_us: soon",
       "", "can_io.tpdo_window_us"},
      {"exo_can_io", io, c, "torque clamp 1e9", K::kEdit, "torque_limit_nm: [40, 40, 40, 40]",
       "torque_limit_nm: [1e9, 40, 40, 40]", "", "can_io.safety.torque_limit_nm[0]"},
      {"exo_can_io", io, c, "wrong list length", K::kEdit, "torque_limit_nm: [40, 40, 40, 40]",
       "torque_limit_nm: [40, 40, 40]", "", "can_io.safety.torque_limit_nm"},
      {"exo_can_io", io, c, "negative timeout", K::kEdit, "command_timeout_cycles: 2",
       "command_timeout_cycles: -2", "", "can_io.safety.command_timeout_cycles"},
      {"exo_can_io", io, c, "bad enum", K::kEdit, "safe_state: zero_torque",
       "safe_state: freewheel", "", "can_io.safety.safe_state"},
      {"exo_can_io", io, c, "rt priority 120", K::kEdit, "dds: {transport: shm}",
       "dds: {transport: shm}\nrt: {fifo_priority: 120}", "", "rt.fifo_priority"},
      {"exo_can_io", io, c, "missing file", K::kEdit, "frame_map: frame_map.yaml",
       "frame_map: no_such_map.yaml", "", "no_such_map.yaml"},
      {"exo_can_io", io, c, "frame map: unknown key", K::kSideEdit, "software_budget_us: 250",
       "software_budjet_us: 250", "config/frame_map.yaml", "timing.software_budjet_us"},
      {"exo_can_io", io, c, "frame map: over bus load", K::kSideEdit, "cycle_rate_hz: 1000",
       "cycle_rate_hz: 4000", "config/frame_map.yaml", "can_io.frame_map"},
      {"exo_can_io", io, c, "not YAML", K::kNotYaml},
      {"exo_can_io", io, c, "nonexistent --config", K::kNonexistent},

      // exo_gait_phase
      {"exo_gait_phase", gait, g, "unknown key", K::kEdit, "kappa: 1.0", "kapa: 1.0", "",
       "gait_phase.coupling.kapa"},
      {"exo_gait_phase", gait, g, "wrong type", K::kEdit, "kappa: 1.0", "kappa: strong", "",
       "gait_phase.coupling.kappa"},
      {"exo_gait_phase", gait, g, "negative gain", K::kEdit, "kappa: 1.0", "kappa: -1.0", "",
       "gait_phase.coupling.kappa"},
      {"exo_gait_phase", gait, g, "gain above its bound", K::kEdit, "gain: 0.8", "gain: 1.8", "",
       "gait_phase.frequency.gain"},
      {"exo_gait_phase", gait, g, "integer expected", K::kEdit, "start_steps: 2",
       "start_steps: 2.5", "", "gait_phase.events.start_steps"},
      {"exo_gait_phase", gait, g, "bad enum in a list", K::kEdit,
       "features: [prev_angle, cuff_force]", "features: [prev_angle, cuff_torque]", "",
       "gait_phase.features"},
      {"exo_gait_phase", gait, g, "wrong list length", K::kEdit, "r0: [1.0, 1.0, 1.0, 1.0]",
       "r0: [1.0, 1.0, 1.0]", "", "gait_phase.amplitude.r0"},
      {"exo_gait_phase", gait, g, "min above max", K::kEdit, "min_period_s: 0.6",
       "min_period_s: 3.0", "", "gait_phase.frequency.max_period_s"},
      {"exo_gait_phase", gait, g, "bad enum (dds)", K::kEdit, "dds: {transport: shm}",
       "dds: {transport: pigeon}", "", "dds.transport"},
      {"exo_gait_phase", gait, g, "not YAML", K::kNotYaml},
      {"exo_gait_phase", gait, g, "nonexistent --config", K::kNonexistent},

      // exo_trajectory
      {"exo_trajectory", traj, t, "unknown key", K::kEdit, "pilot: default", "pilott: default", "",
       "trajectory.pilott"},
      {"exo_trajectory", traj, t, "bad pilot name", K::kEdit, "pilot: default",
       "pilot: ../../etc/passwd", "", "trajectory.pilot"},
      {"exo_trajectory", traj, t, "wrong type", K::kEdit, "alpha: 25.0", "alpha: stiff", "",
       "motion.rmp.alpha"},
      {"exo_trajectory", traj, t, "negative gain", K::kEdit, "alpha: 25.0", "alpha: -25.0", "",
       "motion.rmp.alpha"},
      {"exo_trajectory", traj, t, "gain bound 1e9", K::kEdit, "kp_max_nm_per_rad: 300.0",
       "kp_max_nm_per_rad: 1e9", "", "motion.gains.kp_max_nm_per_rad"},
      {"exo_trajectory", traj, t, "above its bound", K::kEdit, "points: 100", "points: 500", "",
       "motion.recorder.points"},
      {"exo_trajectory", traj, t, "bad enum", K::kEdit, "after_rollout: mean",
       "after_rollout: random", "", "motion.switching.after_rollout"},
      {"exo_trajectory", traj, t, "missing profile", K::kEdit,
       "profile: ../profiles/flat_walking.yaml", "profile: ../profiles/no_such_profile.yaml", "",
       "trajectory.default_policy.profile"},
      {"exo_trajectory", traj, t, "missing policy file", K::kEdit,
       "profile: ../profiles/flat_walking.yaml", "file: no_such.policy", "",
       "trajectory.default_policy.file"},
      {"exo_trajectory", traj, t, "not YAML", K::kNotYaml},
      {"exo_trajectory", traj, t, "nonexistent --config", K::kNonexistent},

      // exo_impedance
      {"exo_impedance", imp, i, "unknown key", K::kEdit, "trajectory_wait_us: 500",
       "trajectory_wiat_us: 500", "", "impedance.trajectory_wiat_us"},
      {"exo_impedance", imp, i, "wrong type", K::kEdit, "trajectory_wait_us: 500",
       "trajectory_wait_us: fast", "", "impedance.trajectory_wait_us"},
      {"exo_impedance", imp, i, "wait above the period", K::kEdit, "trajectory_wait_us: 500",
       "trajectory_wait_us: 1200", "", "impedance.trajectory_wait_us"},
      {"exo_impedance", imp, i, "gain above its bound", K::kEdit, "kp_max_nm_rad: {hip: 500.0",
       "kp_max_nm_rad: {hip: 5001.0", "", "control.gains.kp_max_nm_rad.hip"},
      {"exo_impedance", imp, i, "torque clamp 1e9", K::kEdit, "    hip: 60.0 ", "    hip: 1e9 ", "",
       "control.torque_limit_nm.hip"},
      {"exo_impedance", imp, i, "negative period", K::kEdit, "nominal_period_s: 0.001",
       "nominal_period_s: -0.001", "", "control.nominal_period_s"},
      {"exo_impedance", imp, i, "negative mass", K::kEdit, "mass_kg: 3.0", "mass_kg: -3.0", "",
       "control.model.thigh.mass_kg"},
      {"exo_impedance", imp, i, "bad enum", K::kEdit, "controller: impedance ", "controller: pid ",
       "", "control.controller"},
      {"exo_impedance", imp, i, "not YAML", K::kNotYaml},
      {"exo_impedance", imp, i, "nonexistent --config", K::kNonexistent},

      // exo_learner
      {"exo_learner", learn, l, "unknown key", K::kEdit, "explore: true", "explor: true", "",
       "learner.explor"},
      {"exo_learner", learn, l, "wrong type", K::kEdit, "explore: true", "explore: maybe", "",
       "learner.explore"},
      {"exo_learner", learn, l, "integer expected", K::kEdit, "seed: 1", "seed: one", "",
       "learner.learning.seed"},
      {"exo_learner", learn, l, "negative sigma", K::kEdit, "sigma: 1.0", "sigma: -1.0", "",
       "learner.learning.sigma"},
      {"exo_learner", learn, l, "negative count", K::kEdit, "window_points: 2000",
       "window_points: -2000", "", "learner.intent.window_points"},
      {"exo_learner", learn, l, "bad enum", K::kEdit,
       "algorithm: efficient_pi2_cmaes, rollouts_per_update: 6",
       "algorithm: simulated_annealing, rollouts_per_update: 6", "",
       "learner.learning.shape_gain.algorithm"},
      {"exo_learner", learn, l, "bad joint", K::kEdit,
       "joints: [right_hip, right_knee, left_hip, left_knee]", "joints: [right_hip, right_elbow]",
       "", "learner.learning.joints"},
      {"exo_learner", learn, l, "missing file", K::kEdit, "motion_file: trajectory.yaml",
       "motion_file: no_such_trajectory.yaml", "", "learner.motion_file"},
      {"exo_learner", learn, l, "motion file: gain bound 1e9", K::kSideEdit,
       "kp_max_nm_per_rad: 300.0", "kp_max_nm_per_rad: 1e9", "config/trajectory.yaml",
       "motion.gains.kp_max_nm_per_rad"},
      {"exo_learner", learn, l, "not YAML", K::kNotYaml},
      {"exo_learner", learn, l, "nonexistent --config", K::kNonexistent},

      // exo_monitor
      {"exo_monitor", mon, kMonitorBase, "unknown key", K::kEdit, "json: false", "jsn: false", "",
       "monitor.jsn"},
      {"exo_monitor", mon, kMonitorBase, "wrong type", K::kEdit, "json: false", "json: sometimes",
       "", "monitor.json"},
      {"exo_monitor", mon, kMonitorBase, "bad enum", K::kEdit, "level: info", "level: shouty", "",
       "log.level"},
      {"exo_monitor", mon, kMonitorBase, "negative period", K::kEdit, "dds: {transport: shm}",
       "dds: {transport: shm}\nstatus: {period_s: -1}", "", "status.period_s"},
      {"exo_monitor", mon, kMonitorBase, "not YAML", K::kNotYaml},
      {"exo_monitor", mon, kMonitorBase, "nonexistent --config", K::kNonexistent},

      // exo_record
      {"exo_record", rec, kRecordBase, "unknown key", K::kEdit, "topics: [", "topcs: [", "",
       "record.topcs"},
      {"exo_record", rec, kRecordBase, "wrong type", K::kEdit, "topics: [SensorFrame]",
       "topics: {a: 1}", "", "record.topics"},
      {"exo_record", rec, kRecordBase, "unknown topic", K::kEdit, "[SensorFrame]",
       "[SensorFrame, Telemetry]", "", "record.topics"},
      {"exo_record", rec, kRecordBase, "unwritable directory", K::kEdit,
       "out: /tmp/exo_config_table.exorec", "out: /nonexistent_dir/run.exorec", "", "record.out"},
      {"exo_record", rec, kRecordBase, "misspelt section, so no --out", K::kEdit, "record: {",
       "recrd: {", "", "recrd"},
      {"exo_record", rec, kRecordBase, "not YAML", K::kNotYaml},
      {"exo_record", rec, kRecordBase, "nonexistent --config", K::kNonexistent},

      // exo_replay (the base names a valid recording of one topic, written by the test)
      {"exo_replay", rep, kReplayBase, "unknown key", K::kEdit, "rate: 1.0", "rte: 1.0", "",
       "replay.rte"},
      {"exo_replay", rep, kReplayBase, "negative rate", K::kEdit, "rate: 1.0", "rate: -1.0", "",
       "replay.rate"},
      {"exo_replay", rep, kReplayBase, "missing recording", K::kEdit,
       "exo_config_table_replay.exorec", "exo_config_table_no_such.exorec", "", "replay.in"},
      {"exo_replay", rep, kReplayBase, "misspelt section, so no --in", K::kEdit, "replay: {",
       "rplay: {", "", "rplay"},
      {"exo_replay", rep, kReplayBase, "not YAML", K::kNotYaml},
      {"exo_replay", rep, kReplayBase, "nonexistent --config", K::kNonexistent},

      // exo_experiment
      {"exo_experiment", expt, e, "unknown key", K::kEdit, "warmup_s: 4", "warmup_sec: 4", "",
       "experiment.warmup_sec"},
      {"exo_experiment", expt, e, "wrong type", K::kEdit, "seeds: 10", "seeds: ten", "",
       "experiment.seeds"},
      {"exo_experiment", expt, e, "negative lambda", K::kEdit, "lambdas: [1, 10, 50]",
       "lambdas: [1, -10, 50]", "", "experiment.lambdas[1]"},
      {"exo_experiment", expt, e, "above its bound", K::kEdit, "convergence_band: 0.05",
       "convergence_band: 1e9", "", "experiment.convergence_band"},
      {"exo_experiment", expt, e, "bad enum", K::kEdit, "phase_source: truth",
       "phase_source: astrology", "", "experiment.phase_source"},
      {"exo_experiment", expt, e, "missing profile", K::kEdit,
       "profile: ../profiles/seated_knee_swing.yaml", "profile: ../profiles/no_such_profile.yaml",
       "", "no_such_profile.yaml"},
      {"exo_experiment", expt, e, "learner file: negative sigma", K::kSideEdit, "sigma: 1.0",
       "sigma: -1.0", "experiments/knee_swing_learner.yaml", "learner.learning.sigma"},
      {"exo_experiment", expt, e, "misspelt required section", K::kEdit,
       "experiment:", "experimen:", "", "experimen"},
      {"exo_experiment", expt, e, "unrelated key for the section", K::kEdit,
       "experiment:", "bogus:", "", "bogus"},
      {"exo_experiment", expt, e, "not YAML", K::kNotYaml},
      {"exo_experiment", expt, e, "nonexistent --config", K::kNonexistent},

      // exo_optimize
      {"exo_optimize", opt, kOptimizeBase, "unknown key", K::kEdit, "budget: 1000", "budgett: 1000",
       "", "budgett"},
      {"exo_optimize", opt, kOptimizeBase, "wrong type", K::kEdit, "n: 10", "n: ten", "", "n"},
      {"exo_optimize", opt, kOptimizeBase, "negative dimension", K::kEdit, "n: 10", "n: -4", "",
       "n"},
      {"exo_optimize", opt, kOptimizeBase, "negative constant", K::kEdit, "d: 1.0", "d: -1", "",
       "table1.d"},
      {"exo_optimize", opt, kOptimizeBase, "bad enum", K::kEdit, "algorithm: efficient_pi2_cmaes",
       "algorithm: annealing", "", "algorithm"},
      {"exo_optimize", opt, kOptimizeBase, "not YAML", K::kNotYaml},
      {"exo_optimize", opt, kOptimizeBase, "nonexistent --config", K::kNonexistent},
  };
}

std::string replace_first(const std::string& text, const std::string& find,
                          const std::string& replace) {
  const auto at = text.find(find);
  if (at == std::string::npos) return text;
  return text.substr(0, at) + replace + text.substr(at + find.size());
}

// The file without its `rt:` lines.
std::string without_rt(const std::string& text) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("rt:", 0) != 0) out << line << "\n";
  }
  return out.str();
}

// The file on the given DDS domain (a flow or a block `dds:` section; none: unchanged).
std::string on_domain(const std::string& text, int domain) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  const std::string id = "domain_id: " + std::to_string(domain);
  while (std::getline(in, line)) {
    if (line.rfind("dds: {", 0) == 0) {
      line = "dds: {" + id + ", " + line.substr(6);
    } else if (line == "dds:") {
      line += "\n  " + id;
    }
    out << line << "\n";
  }
  return out.str();
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

struct Outcome {
  std::optional<int> exit_code;
  std::vector<std::string> stderr_lines;  // the non-empty ones
  double seconds = 0;
};

Outcome run(const std::vector<std::string>& argv, const fs::path& stderr_file) {
  const auto start = std::chrono::steady_clock::now();
  Outcome o;
  {
    test::Process p(argv, stderr_file.string());
    o.exit_code = p.wait(kRunTimeout);
    // Not exited in time: the destructor kills it.
  }
  o.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::istringstream err(test::read_file(stderr_file.string()));
  std::string line;
  while (std::getline(err, line)) {
    if (!line.empty()) o.stderr_lines.push_back(line);
  }
  return o;
}

// " key: " in `config error: file: key: problem`; a file name as "/name: " or " name: ".
bool names_it(const std::string& line, const std::string& what) {
  return line.find(" " + what + ": ") != std::string::npos ||
         line.find("/" + what + ": ") != std::string::npos;
}

TEST(ConfigTable, EveryExecutableRefusesEveryBrokenFileWithExitTwoAndOneLineNamingTheKey) {
  const fs::path dir = "/tmp/exo_config_table_" + std::to_string(getpid());
  fs::remove_all(dir);
  fs::create_directories(dir);
  // Removed however the test ends; EXO_TEST_KEEP=1 keeps the files for a look afterwards.
  struct Cleanup {
    fs::path dir;
    ~Cleanup() {
      std::error_code ec;
      if (std::getenv("EXO_TEST_KEEP") == nullptr) fs::remove_all(dir, ec);
    }
  } cleanup{dir};
  for (const char* sub : {"config", "profiles", "experiments"}) {
    fs::copy(fs::path(EXO_SOURCE_DIR) / "deploy" / sub, dir / sub, fs::copy_options::recursive);
  }
  {
    // exo_replay's base: a valid recording (docs/recording.md) of one topic and no samples.
    std::ofstream f("/tmp/exo_config_table_replay.exorec", std::ios::binary);
    const std::string name = "exo/CycleRecord", type = "exo::CycleRecord";
    const std::uint32_t version = 1, topics = 1;
    const auto n_name = static_cast<std::uint16_t>(name.size());
    const auto n_type = static_cast<std::uint16_t>(type.size());
    f.write("EXOREC\r\n", 8);
    f.write(reinterpret_cast<const char*>(&version), 4);
    f.write(reinterpret_cast<const char*>(&topics), 4);
    f.write(reinterpret_cast<const char*>(&n_name), 2);
    f.write(name.data(), n_name);
    f.write(reinterpret_cast<const char*>(&n_type), 2);
    f.write(type.data(), n_type);
  }
  const int domain = test::unique_domain_id();
  const bool expect_wrong_key = std::getenv("EXO_CONFIG_TABLE_WRONG_KEY") != nullptr;

  struct Printed {
    std::string exe, variant, key, first_line;
  };
  std::vector<Printed> printed;
  double total_s = 0;
  int n = 0;
  for (const Row& row : table()) {
    ++n;
    SCOPED_TRACE(std::string(row.exe) + ": " + row.variant);
    const std::string tag = "row" + std::to_string(n);
    const std::string base_text =
        is_inline(row.base) ? std::string(row.base) : test::read_file((dir / row.base).string());
    ASSERT_FALSE(base_text.empty()) << row.base;
    // The broken file sits beside its base, so that the base's relative paths still resolve.
    const fs::path base_dir = is_inline(row.base) ? dir / "config" : (dir / row.base).parent_path();
    fs::path config = base_dir / (tag + "_" + row.exe + ".yaml");
    std::string expected = row.names;
    std::string text = without_rt(base_text);
    switch (row.kind) {
      case Kind::kEdit:
        ASSERT_NE(text.find(row.find), std::string::npos) << "not in the base: " << row.find;
        text = replace_first(text, row.find, row.replace);
        break;
      case Kind::kSideEdit: {
        const fs::path side = dir / row.side;
        const std::string side_text = test::read_file(side.string());
        ASSERT_NE(side_text.find(row.find), std::string::npos) << "not in " << row.side;
        const std::string broken_name = tag + "_" + side.filename().string();
        write(side.parent_path() / broken_name, replace_first(side_text, row.find, row.replace));
        const std::string reference = ": " + side.filename().string();
        ASSERT_NE(text.find(reference), std::string::npos) << row.base << " does not name it";
        text = replace_first(text, reference, ": " + broken_name);
        break;
      }
      case Kind::kNotYaml:
        text = kNotYamlText;
        expected = config.filename().string();
        break;
      case Kind::kNonexistent:
        config = dir / "no_such_dir" / config.filename();
        expected = config.filename().string();
        break;
    }
    if (row.kind != Kind::kNonexistent) write(config, on_domain(text, domain));

    std::vector<std::string> argv = {row.bin, "--config", config.string()};
    if (std::string(row.exe) == "exo_experiment") {
      argv.insert(argv.end(), {"--out", (dir / "experiment_out").string()});
    }
    const Outcome o = run(argv, dir / (tag + ".stderr"));
    total_s += o.seconds;
    if (expect_wrong_key) expected += "_wrong";

    const std::string first = o.stderr_lines.empty() ? std::string() : o.stderr_lines.front();
    printed.push_back({row.exe, row.variant, expected, first});
    std::string all;
    for (const std::string& line : o.stderr_lines) all += line + "\n";
    ASSERT_TRUE(o.exit_code.has_value()) << "still running after 5 s (killed)\n" << all;
    EXPECT_EQ(*o.exit_code, 2) << all;
    EXPECT_EQ(o.stderr_lines.size(), 1u) << "not exactly one line on stderr:\n" << all;
    EXPECT_EQ(first.rfind("config error: ", 0), 0u) << first;
    EXPECT_TRUE(names_it(first, expected)) << "does not name '" << expected << "': " << first;
  }
  // Nothing was started: the experiment did not create its output folder either.
  EXPECT_FALSE(fs::exists(dir / "experiment_out"));

  std::printf("\n| executable | broken | named | first line of stderr |\n|---|---|---|---|\n");
  for (const Printed& p : printed) {
    std::string line = p.first_line;
    const std::string prefix = dir.string() + "/";
    for (auto at = line.find(prefix); at != std::string::npos; at = line.find(prefix)) {
      line.erase(at, prefix.size());
    }
    std::printf("| %s | %s | `%s` | `%s` |\n", p.exe.c_str(), p.variant.c_str(), p.key.c_str(),
                line.c_str());
  }
  std::printf("\n%zu rows, %.2f s in the executables\n", printed.size(), total_s);
}

}  // namespace
}  // namespace exo
