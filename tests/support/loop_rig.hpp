#pragma once
/// The closed loop as deployed, for process tests: the deployed configuration files with the
/// test's own DDS domain, virtual buses and paths (Rig), and a DDS observer that records every
/// SensorFrame, DesiredTrajectory, JointCommand and ServiceStatus without losing samples
/// (Observer, Seen, run_for). Used by the loop and the fault-campaign tests.
///
/// The including test defines EXO_SOURCE_DIR.

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "dds/endpoints.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo::test {

// The deployed configuration files with this test's domain, buses and paths.
struct Rig {
  int domain = unique_domain_id();
  std::string dir, truth;

  /// `sim_extra`: more lines of the `sim:` section (indented by two spaces), e.g. faults.
  /// `dds_settings`: the services' `dds:` keys but domain_id (e.g. a profile file).
  explicit Rig(const std::string& name = "loop", const std::string& sim_extra = "",
               const std::string& dds_settings = "transport: shm") {
    dir = "/tmp/exo_" + name + "_test_" + std::to_string(getpid());
    truth = dir + "/truth.csv";
    std::system(("rm -rf " + dir + " && mkdir -p " + dir + "/config").c_str());
    const std::string tag = "l" + std::to_string(getpid());
    const std::string deployed = std::string(EXO_SOURCE_DIR) + "/deploy/config/";
    const std::string dds =
        "dds: {" + dds_settings + ", domain_id: " + std::to_string(domain) + "}\n";
    auto without_dds = [](const std::string& text) {
      // Drops the top-level `dds:` entry, in flow or block style (its indented lines).
      std::string out, line;
      std::istringstream in(text);
      bool in_dds = false;
      while (std::getline(in, line)) {
        if (line.rfind("dds:", 0) == 0) {
          in_dds = true;
          continue;
        }
        if (in_dds && !line.empty() && (line[0] == ' ' || line[0] == '#')) continue;
        in_dds = false;
        out += line + "\n";
      }
      return out;
    };
    // The deployed real-time settings (SCHED_FIFO priorities): the loop is tested as deployed.
    auto rt_line = [&](const std::string& file) { return rt_line_of(deployed + file); };
    std::ofstream(dir + "/config/sim.yaml")
        << dds << rt_line("sim.yaml") << "sim:\n  physics_file: " << deployed
        << "sim_physics.yaml\n  frame_map: " << deployed
        << "frame_map.yaml\n  profile: " << EXO_SOURCE_DIR
        << "/deploy/profiles/flat_walking.yaml\n  buses:\n    actuators: {backend: virtual, "
        << "virtual: {name: " << tag
        << "_act}}\n    sensors: {backend: virtual, virtual: {name: " << tag
        << "_sen}}\n  ground_truth_csv: " << truth << "\n  ground_truth_rate_hz: 1000\n"
        << sim_extra;
    std::ofstream(dir + "/config/can_io.yaml")
        << dds << rt_line("can_io.yaml") << "can_io:\n  frame_map: " << deployed
        << "frame_map.yaml\n"
        << "  buses:\n    actuators: {backend: virtual, virtual: {name: " << tag
        << "_act}}\n    sensors: {backend: virtual, virtual: {name: " << tag << "_sen}}\n"
        << "  master: {startup_grace_ms: 1500}\n";
    std::ofstream(dir + "/config/gait_phase.yaml")
        << dds << without_dds(read_file(deployed + "gait_phase.yaml"));
    // The deployed trajectory file without persistence (and its paths made absolute).
    std::string tr = without_dds(read_file(deployed + "trajectory.yaml"));
    const std::string pd = "policy_dir: /var/tmp/exo/policies";
    if (auto at = tr.find(pd); at != std::string::npos)
      tr.replace(at, pd.size(), "policy_dir: \"\"");
    const std::string prof = "profile: ../profiles/";
    if (auto at = tr.find(prof); at != std::string::npos) {
      tr.replace(at, prof.size(), "profile: " + std::string(EXO_SOURCE_DIR) + "/deploy/profiles/");
    }
    std::ofstream(dir + "/config/trajectory.yaml") << dds << tr;
    std::ofstream(dir + "/config/impedance.yaml")
        << dds << without_dds(read_file(deployed + "impedance.yaml"));
    // The deployed learner: its motion section and start policy from this rig's trajectory
    // file, checkpoint and progress in the rig's directory.
    std::string ln = without_dds(read_file(deployed + "learner.yaml"));
    auto replace_value = [&ln](const std::string& key, const std::string& value) {
      const std::size_t at = ln.find(key + ":");
      if (at == std::string::npos) return;
      const std::size_t end = ln.find('\n', at);
      ln.replace(at, end - at, key + ": " + value);
    };
    replace_value("motion_file", dir + "/config/trajectory.yaml");
    replace_value("checkpoint_file", dir + "/learner_checkpoint.txt");
    replace_value("progress_file", progress());
    // No SPGP training here: a newly published intent model moves the via-point term's level
    // (it compares q_d with the intent) in the middle of the run, which is a change of the
    // objective, not learning; the intent stays exo_gait_phase's fallback (measured q).
    replace_value("enabled", "false");
    std::ofstream(dir + "/config/learner.yaml") << "dds: {transport: shm, domain_id: " << domain
                                                << ", qos: {records: {history_depth: 256}}}\n"
                                                << ln;
  }
  std::string progress() const { return dir + "/learner_progress.jsonl"; }
  ~Rig() {
    if (std::getenv("EXO_KEEP_TEST_DIR") == nullptr) std::system(("rm -rf " + dir).c_str());
  }

  /// Starts a service with its file of this rig; its log (stderr) goes to `log_name`.log
  /// (default: the service's name; a restart needs another name to keep the first log).
  /// With audit_rt(), under the real-time audit tool.
  Process start(const std::string& bin, const std::string& name,
                const std::string& log_name = "") const {
    if (!audit_library.empty()) {
      setenv("LD_PRELOAD", audit_library.c_str(), 1);
      setenv("EXO_RT_AUDIT_FILE", audit_file().c_str(), 1);
    }
    Process p({binary(bin), "--config", dir + "/config/" + name + ".yaml", "--log-level", "info"},
              dir + "/" + (log_name.empty() ? name : log_name) + ".log");
    if (!audit_library.empty()) {
      unsetenv("LD_PRELOAD");
      unsetenv("EXO_RT_AUDIT_FILE");
    }
    return p;
  }
  /// `bin`, or the executable of that name in $EXO_TEST_BIN_DIR when that is set (a copy of
  /// the build's bin/ elsewhere: the tests run against another build, or survive a
  /// `pkill -f build/bin/exo_` of someone else's cleanup).
  static std::string binary(const std::string& bin) {
    const char* dir = std::getenv("EXO_TEST_BIN_DIR");
    if (dir == nullptr || *dir == '\0') return bin;
    return std::string(dir) + "/" + bin.substr(bin.rfind('/') + 1);
  }
  /// Services started from now on run under the real-time audit (tests/tools/
  /// rt_audit_preload.cpp): each writes a line to audit_file() when it stops cleanly.
  void audit_rt(const std::string& library) { audit_library = library; }
  std::string audit_file() const { return dir + "/rt_audit.txt"; }
  std::string audit_library;
  std::string log(const std::string& name) const { return read_file(dir + "/" + name + ".log"); }
};

// The test's view of the domain. Its readers keep 2000 samples (two seconds at 1 kHz): the loop
// itself takes most of this 2-core machine, and an observer that falls behind for a moment must
// not lose samples (with the services' depth of 4 and a 16-slot hand-off it lost ~5 % under
// load, which is the observer's problem, not the loop's). Samples are taken on the test's thread.
struct Observer {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::Reader<exo::SensorFramePubSubType>> frames;
  std::unique_ptr<dds::Reader<exo::DesiredTrajectoryPubSubType>> desired;
  std::unique_ptr<dds::Reader<exo::JointCommandPubSubType>> commands;
  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status;
  dds::Wakeup wake;
  bool fifo = false;

  explicit Observer(int domain) : Observer(domain, "", "") {}
  // With a Fast DDS profile of its own (e.g. DDS Security credentials, docs/security.md).
  Observer(int domain, const std::string& profile_file, const std::string& profile_name) {
    // The observer must not lose samples when the machine is loaded: its thread (and the Fast
    // DDS threads its participant creates, which inherit the policy) run SCHED_FIFO below the
    // loop's priorities where that is permitted; otherwise the test runs as it is.
    sched_param p{};
    p.sched_priority = 50;
    fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = "observer";
    c.profile_file = profile_file;
    c.profile_name = profile_name;
    c.transport = dds::Transport::kSharedMemory;
    c.qos.realtime.history_depth = 2000;
    participant = std::make_unique<dds::Participant>(c);
    frames = std::make_unique<dds::Reader<exo::SensorFramePubSubType>>(
        *participant, dds::topics::kSensorFrame, dds::TopicClass::kRealTime, &wake);
    desired = std::make_unique<dds::Reader<exo::DesiredTrajectoryPubSubType>>(
        *participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime, &wake);
    commands = std::make_unique<dds::Reader<exo::JointCommandPubSubType>>(
        *participant, dds::topics::kJointCommand, dds::TopicClass::kRealTime, &wake);
    status = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, &wake);
  }
};

struct Seen {
  std::map<std::uint64_t, std::int64_t> frames;            // seq -> stamp
  std::map<std::uint64_t, std::int64_t> desired;           // seq -> stamp
  std::map<std::uint64_t, std::int64_t> desired_received;  // seq -> taken by the observer
  std::map<std::uint64_t, std::uint32_t> desired_policy;   // seq -> right leg's policy id
  double kp_sum = 0.0;                                     // sum of K_P over joints and samples
  std::uint64_t kp_samples = 0;
  struct Command {
    std::int64_t stamp = 0;
    exo::ControlMode mode = exo::MODE_ZERO_TORQUE;
    std::int64_t received_ns = 0;
  };
  std::map<std::uint64_t, Command> commands;
  std::map<std::string, exo::ServiceStatus> status;              // newest per service
  std::map<std::string, std::vector<exo::ServiceState>> states;  // every state reported
  std::uint64_t duplicate_commands = 0;
};

inline void drain(Observer& o, Seen& s) {
  exo::SensorFrame f;
  exo::DesiredTrajectory d;
  exo::JointCommand c;
  exo::ServiceStatus st;
  while (o.frames->take(f)) s.frames[f.seq()] = f.source_stamp_ns();
  while (o.desired->take(d)) {
    s.desired[d.seq()] = d.source_stamp_ns();
    s.desired_received[d.seq()] = rt::now_ns();
    s.desired_policy[d.seq()] = d.policy_id()[0];
    for (double kp : d.kp_nm_per_rad()) s.kp_sum += kp;
    ++s.kp_samples;
  }
  while (o.commands->take(c)) {
    if (s.commands.count(c.seq()) != 0) ++s.duplicate_commands;
    s.commands[c.seq()] = Seen::Command{c.source_stamp_ns(), c.mode(), rt::now_ns()};
  }
  while (o.status->take(st)) {
    s.status[st.service().c_str()] = st;
    s.states[st.service().c_str()].push_back(st.state());
  }
}

inline void run_for(Observer& o, Seen& s, std::chrono::nanoseconds d) {
  const std::int64_t until = rt::now_ns() + d.count();
  while (rt::now_ns() < until) {
    (void)dds::Wakeup::wait_any({o.wake.fd()}, 10'000'000);
    o.wake.drain();
    drain(o, s);
  }
}

/// One service's report of the real-time audit tool.
struct RtAuditLine {
  std::string service;
  double audited_s = 0.0;
  std::uint64_t allocations = 0, frees = 0, locks = 0;
  std::string sites, line;
};

/// Every report in the audit file (one line per cleanly stopped service).
inline std::vector<RtAuditLine> rt_audit_lines(const std::string& file) {
  std::vector<RtAuditLine> out;
  std::istringstream in(read_file(file));
  std::string line;
  auto field = [](const std::string& l, const std::string& key) {
    const std::size_t at = l.find(" " + key + "=");
    if (at == std::string::npos) return std::string();
    const std::size_t from = at + key.size() + 2;
    return l.substr(from, l.find(' ', from) - from);
  };
  while (std::getline(in, line)) {
    if (line.rfind("rt_audit ", 0) != 0) continue;
    RtAuditLine r;
    r.line = line;
    r.service = field(line, "service");
    r.audited_s = std::atof(field(line, "audited_s").c_str());
    r.allocations = std::strtoull(field(line, "allocations").c_str(), nullptr, 10);
    r.frees = std::strtoull(field(line, "frees").c_str(), nullptr, 10);
    r.locks = std::strtoull(field(line, "locks").c_str(), nullptr, 10);
    r.sites = field(line, "sites");
    out.push_back(r);
  }
  return out;
}

// The five executables of the loop (the test target's EXO_*_BIN, which this header does not
// see: not every target that includes it defines them).
struct LoopBins {
  const char* sim;
  const char* can_io;
  const char* gait_phase;
  const char* trajectory;
  const char* impedance;
};

// The loop's five processes on `rig`, the simulator first (its buses exist for exo_can_io).
inline std::vector<Process> start_loop(Rig& rig, const LoopBins& bins) {
  std::vector<Process> loop;
  loop.push_back(rig.start(bins.sim, "sim"));
  loop.push_back(rig.start(bins.can_io, "can_io"));
  loop.push_back(rig.start(bins.gait_phase, "gait_phase"));
  loop.push_back(rig.start(bins.trajectory, "trajectory"));
  loop.push_back(rig.start(bins.impedance, "impedance"));
  return loop;
}

// True once an observer of the caller's own (not the tool under test) has seen exo_can_io
// operational and 500 JointCommands, within `timeout`.
inline bool wait_loop_up(int domain, std::chrono::nanoseconds timeout) {
  Observer obs(domain);
  Seen s;
  const std::int64_t until = rt::now_ns() + timeout.count();
  while (rt::now_ns() < until) {
    run_for(obs, s, std::chrono::milliseconds(200));
    if (s.status.count("exo_can_io") != 0 &&
        s.status.at("exo_can_io").state() == exo::STATE_ACTIVE && s.commands.size() > 500) {
      return true;
    }
  }
  return false;
}

inline std::optional<std::uint64_t> counter_of(const exo::ServiceStatus& s,
                                               const std::string& name) {
  for (const exo::NamedCounter& c : s.counters()) {
    if (name == c.name().c_str()) return c.value();
  }
  return std::nullopt;
}

}  // namespace exo::test
