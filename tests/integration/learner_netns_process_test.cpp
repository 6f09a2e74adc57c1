// exo_learner on "another host": two network namespaces joined by a veth pair, the real-time
// services (exo_sim, exo_can_io, exo_gait_phase, exo_trajectory, exo_impedance) in one, exo_learner
// in the other (issue 7, docs/architecture.md "Learner on another host").
//  * Simple discovery with unicast initial peers: every real-time participant is shared memory
//    only; exo_gait_phase and exo_trajectory (the two services the learner talks to) add a
//    second participant for the learner's topics (`learner_dds:`, UDP on the veth address, the
//    learner's address as initial peer); the learner runs `transport: udp` and lists the
//    real-time side's address. Learning works across the link (updates in the learner's
//    progress file, exo_trajectory runs the learner's policies: DesiredTrajectory's policy_id
//    becomes non-zero), the real-time topics stay on shared memory (packet counters of lo and
//    the veth in the real-time namespace). Link down for 8 s: the loop runs on the last accepted
//    policy and the outage adds no deadline misses and loses no samples in exo_can_io,
//    exo_gait_phase, exo_trajectory and exo_impedance against an 8 s baseline (ServiceStatus
//    per period); link up: learning resumes.
//  * Discovery Server: fast-discovery-server in the real-time namespace; the learner and the
//    two learner-link participants are its clients (UDP); learning works.
// The test process observes the real-time side from inside its namespace (setns before its
// participant exists: Fast DDS's shared-memory locators carry a host id derived from the
// addresses of the namespace it runs in). Skips when not root or `ip netns` is refused.

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoints.hpp"
#include "dds/rt_endpoints.hpp"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "netns.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using test::EnterNetns;
using test::ip_binary;
using test::Netns;
using test::OneLoopAtATime;
using test::Process;
using test::read_file;
using namespace std::chrono_literals;

std::size_t count_lines(const std::string& path) {
  std::ifstream in(path);
  std::size_t n = 0;
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) ++n;
  }
  return n;
}

enum class Discovery { kInitialPeers, kServer };

constexpr int kServerPort = 11811;

// The deployed configuration files with this test's domain, buses, paths and DDS settings.
struct Rig {
  const Netns& net;
  Discovery discovery;
  int domain = test::unique_domain_id();
  std::string dir, progress;

  Rig(const Netns& n, Discovery d) : net(n), discovery(d) {
    dir = "/tmp/exo_learner_netns_test_" + std::to_string(getpid());
    progress = dir + "/progress.jsonl";
    std::system(("rm -rf " + dir + " && mkdir -p " + dir + "/config").c_str());
    const std::string tag = "n" + std::to_string(getpid());
    const std::string deployed = std::string(EXO_SOURCE_DIR) + "/deploy/config/";
    auto without_dds = [](const std::string& text) {
      std::string out, line;
      std::istringstream in(text);
      bool in_block = false;
      while (std::getline(in, line)) {
        if (line.rfind("dds:", 0) == 0) {
          in_block = line == "dds:";  // a block: its indented lines go too
          continue;
        }
        if (in_block && (line.empty() || line[0] == ' ')) continue;
        in_block = false;
        out += line + "\n";
      }
      return out;
    };
    auto rt_line = [&](const std::string& file) { return test::rt_line_of(deployed + file); };
    const std::string buses = "  buses:\n    actuators: {backend: virtual, virtual: {name: " + tag +
                              "_act}}\n    sensors: {backend: virtual, virtual: {name: " + tag +
                              "_sen}}\n";
    std::ofstream(cfg("sim")) << rt_dds(false) << rt_line("sim.yaml")
                              << "sim:\n  physics_file: " << deployed
                              << "sim_physics.yaml\n  frame_map: " << deployed
                              << "frame_map.yaml\n  profile: " << EXO_SOURCE_DIR
                              << "/deploy/profiles/flat_walking.yaml\n"
                              << buses;
    std::ofstream(cfg("can_io")) << rt_dds(false) << rt_line("can_io.yaml")
                                 << "can_io:\n  frame_map: " << deployed << "frame_map.yaml\n"
                                 << buses << "  master: {startup_grace_ms: 1500}\n";
    std::ofstream(cfg("gait_phase"))
        << rt_dds(true) << without_dds(read_file(deployed + "gait_phase.yaml"));
    // The deployed trajectory file without persistence, its paths made absolute.
    std::string tr = without_dds(read_file(deployed + "trajectory.yaml"));
    replace(tr, "policy_dir: /var/tmp/exo/policies", "policy_dir: \"\"");
    replace(tr, "profile: ../profiles/",
            "profile: " + std::string(EXO_SOURCE_DIR) + "/deploy/profiles/");
    std::ofstream(cfg("trajectory")) << rt_dds(true) << tr;
    std::ofstream(cfg("impedance"))
        << rt_dds(false) << without_dds(read_file(deployed + "impedance.yaml"));
    // The deployed learner file; its motion section is the test's trajectory file.
    std::string le = without_dds(read_file(deployed + "learner.yaml"));
    replace(le, "motion_file: trajectory.yaml", "motion_file: " + cfg("trajectory"));
    replace(le, "checkpoint_file: /var/tmp/exo_learner/checkpoint.txt",
            "checkpoint_file: " + dir + "/state/checkpoint.txt");
    replace(le, "progress_file: /var/tmp/exo_learner/progress.jsonl", "progress_file: " + progress);
    // The deployed 6 rollouts per update: an update every ~8 s per leg.
    std::ofstream(cfg("learner")) << learner_dds() << le;
  }
  ~Rig() {
    if (std::getenv("EXO_KEEP_TEST_DIR") == nullptr) std::system(("rm -rf " + dir).c_str());
    std::system("fastdds shm clean >/dev/null 2>&1");
  }
  Rig(const Rig&) = delete;
  Rig& operator=(const Rig&) = delete;

  static void replace(std::string& text, const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at == std::string::npos) {
      ADD_FAILURE() << "the deployed file no longer has \"" << from << "\"";
      return;
    }
    text.replace(at, from.size(), to);
  }
  std::string cfg(const std::string& name) const { return dir + "/config/" + name + ".yaml"; }
  std::string server() const { return net.rt_addr + ":" + std::to_string(kServerPort); }

  // Real-time side: every participant shared memory only (the real-time topics never leave
  // the host). The two services the learner talks to add a second participant for the
  // learner's topics (`learner_dds:`, UDP on the veth address, the learner's address as initial
  // peer, or a client of the Discovery Server). Fast DDS 2.9 does not match a shared-memory-only
  // participant with one that has both transports (measured: dds_probe shm <-> both, no match),
  // which is why the learner link is a participant of its own (docs/architecture.md).
  std::string rt_dds(bool talks_to_learner) const {
    std::string d = "dds: {domain_id: " + std::to_string(domain) + ", transport: shm}\n";
    if (!talks_to_learner) return d;
    d += "learner_dds: {domain_id: " + std::to_string(domain) + ", transport: udp, " +
         "udp_interfaces: [" + net.rt_addr + "], ";
    if (discovery == Discovery::kServer) return d + "discovery_server: \"" + server() + "\"}\n";
    return d + "initial_peers: [" + net.ln_addr + "]}\n";
  }
  std::string learner_dds() const {
    std::string d = "dds:\n  domain_id: " + std::to_string(domain) + "\n  transport: udp\n";
    if (discovery == Discovery::kServer) {
      d += "  discovery_server: \"" + server() + "\"\n";
    } else {
      d += "  initial_peers: [" + net.rt_addr + "]\n";
    }
    return d + "  qos: {records: {history_depth: 256}}\n";
  }
  dds::DdsConfig observer_dds() const {
    dds::DdsConfig c;
    c.domain_id = domain;
    c.participant_name = "observer";
    c.transport = dds::Transport::kSharedMemory;  // it watches the real-time side
    return c;
  }

  Process start_rt(const std::string& bin, const std::string& name) const {
    return Process(net.in(net.rt, {bin, "--config", cfg(name), "--log-level", "info"}),
                   dir + "/" + name + ".log");
  }
  Process start_learner() const {
    return Process(net.in(net.ln, {EXO_LEARNER_BIN, "--config", cfg("learner"), "--fresh"}),
                   dir + "/learner.log");
  }
  Process start_server() const {
    return Process(net.in(net.rt, {"fast-discovery-server", "-i", "0", "-l", net.rt_addr, "-p",
                                   std::to_string(kServerPort)}),
                   dir + "/server.log");
  }
  std::string log(const std::string& name) const { return read_file(dir + "/" + name + ".log"); }
  std::size_t updates() const { return count_lines(progress); }
};

// The test's view of the real-time side, from inside its namespace.
struct Observer {
  std::unique_ptr<dds::Participant> participant;
  std::unique_ptr<dds::RtReader<exo::DesiredTrajectoryPubSubType>> desired;
  std::unique_ptr<dds::RtReader<exo::JointCommandPubSubType>> commands;
  std::unique_ptr<dds::Reader<exo::ServiceStatusPubSubType>> status;
  dds::Wakeup wake;

  explicit Observer(const dds::DdsConfig& c) {
    // SCHED_FIFO below the loop while the participant's threads are created (they inherit it),
    // so the observer keeps up with 1 kHz on a loaded machine; the main thread goes back to
    // SCHED_OTHER so that nothing it starts later inherits a real-time policy.
    sched_param p{};
    p.sched_priority = 50;
    const bool fifo = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
    participant = std::make_unique<dds::Participant>(c);
    desired = std::make_unique<dds::RtReader<exo::DesiredTrajectoryPubSubType>>(
        *participant, dds::topics::kDesiredTrajectory, dds::TopicClass::kRealTime, &wake);
    commands = std::make_unique<dds::RtReader<exo::JointCommandPubSubType>>(
        *participant, dds::topics::kJointCommand, dds::TopicClass::kRealTime, &wake);
    status = std::make_unique<dds::Reader<exo::ServiceStatusPubSubType>>(
        *participant, dds::topics::kServiceStatus, dds::TopicClass::kStatus, &wake);
    if (fifo) {
      p.sched_priority = 0;
      (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
    }
  }
};

struct Seen {
  std::map<std::string, exo::ServiceStatus> status;  // newest per service
  std::array<std::uint32_t, 2> policy_id{0, 0};      // newest DesiredTrajectory's, per leg
  std::uint32_t max_policy_id = 0;
  std::uint64_t desired = 0, commands = 0, impedance_commands = 0;
  std::uint64_t last_command_seq = 0, max_command_seq_step = 0;
  std::int64_t last_command_ns = 0, max_command_interval_ns = 0;
  // Every ServiceStatus's (stamp, deadline_misses), per service.
  std::map<std::string, std::vector<std::pair<std::int64_t, std::uint64_t>>> misses;
  // Every ServiceStatus's (stamp, state), per service.
  std::map<std::string, std::vector<std::pair<std::int64_t, exo::ServiceState>>> states;

  void new_window() {
    desired = commands = impedance_commands = 0;
    max_command_seq_step = 0;
    max_command_interval_ns = 0;
  }
};

void drain(Observer& o, Seen& s) {
  exo::DesiredTrajectory d;
  exo::JointCommand c;
  exo::ServiceStatus st;
  while (o.desired->take(d)) {
    ++s.desired;
    for (std::size_t leg = 0; leg < 2; ++leg) {
      s.policy_id[leg] = d.policy_id()[leg];
      s.max_policy_id = std::max(s.max_policy_id, d.policy_id()[leg]);
    }
  }
  while (o.commands->take(c)) {
    const std::int64_t now = rt::now_ns();
    if (s.commands > 0) {
      if (c.seq() > s.last_command_seq) {
        s.max_command_seq_step = std::max(s.max_command_seq_step, c.seq() - s.last_command_seq);
      }
      s.max_command_interval_ns = std::max(s.max_command_interval_ns, now - s.last_command_ns);
    }
    ++s.commands;
    if (c.mode() == exo::MODE_IMPEDANCE) ++s.impedance_commands;
    s.last_command_seq = c.seq();
    s.last_command_ns = now;
  }
  while (o.status->take(st)) {
    s.status[st.service().c_str()] = st;
    s.misses[st.service().c_str()].emplace_back(st.stamp_ns(), st.deadline_misses());
    s.states[st.service().c_str()].emplace_back(st.stamp_ns(), st.state());
  }
}

// Median over the status periods inside [t0_ns, t1_ns] of one service's deadline misses per
// second. A median, not a total: this VM stalls now and then for up to a second whatever the
// link does (a bare SCHED_FIFO 1 kHz sleeper wakes > 3 ms late 50 times in 20 s here, see
// docs/performance.md), and one stall would dominate a total; a loop blocked by the outage
// would miss deadlines in most periods of the window and raise the median.
double median_misses_per_s(const Seen& s, const std::string& service, std::int64_t t0_ns,
                           std::int64_t t1_ns) {
  const auto it = s.misses.find(service);
  if (it == s.misses.end()) return 0.0;
  std::vector<double> rates;
  const auto& h = it->second;
  for (std::size_t i = 1; i < h.size(); ++i) {
    if (h[i - 1].first < t0_ns || h[i].first > t1_ns || h[i].first <= h[i - 1].first) continue;
    const double dt = static_cast<double>(h[i].first - h[i - 1].first) * 1e-9;
    rates.push_back(static_cast<double>(h[i].second - h[i - 1].second) / dt);
  }
  if (rates.empty()) return 0.0;
  std::sort(rates.begin(), rates.end());
  return rates[rates.size() / 2];
}

// Fraction of one service's status samples stamped inside [t0_ns, t1_ns] that say active.
double active_fraction(const Seen& s, const std::string& service, std::int64_t t0_ns,
                       std::int64_t t1_ns) {
  const auto it = s.states.find(service);
  if (it == s.states.end()) return 0.0;
  int n = 0, active = 0;
  for (const auto& [stamp, state] : it->second) {
    if (stamp < t0_ns || stamp > t1_ns) continue;
    ++n;
    active += state == exo::STATE_ACTIVE ? 1 : 0;
  }
  return n == 0 ? 0.0 : static_cast<double>(active) / n;
}

void run_for(Observer& o, Seen& s, std::chrono::nanoseconds d) {
  const std::int64_t until = rt::now_ns() + d.count();
  while (rt::now_ns() < until) {
    (void)dds::Wakeup::wait_any({o.wake.fd()}, 10'000'000);
    o.wake.drain();
    drain(o, s);
  }
}

template <typename Pred>
bool run_until(Observer& o, Seen& s, std::chrono::seconds timeout, Pred done) {
  const std::int64_t until = rt::now_ns() + std::chrono::nanoseconds(timeout).count();
  while (rt::now_ns() < until) {
    run_for(o, s, 100ms);
    if (done()) return true;
  }
  return false;
}

std::optional<std::uint64_t> counter_of(const exo::ServiceStatus& s, const std::string& name) {
  for (const exo::NamedCounter& c : s.counters()) {
    if (name == c.name().c_str()) return c.value();
  }
  return std::nullopt;
}

const std::array<const char*, 4> kLoop = {"exo_can_io", "exo_gait_phase", "exo_trajectory",
                                          "exo_impedance"};

double seconds_since(std::int64_t t0) { return static_cast<double>(rt::now_ns() - t0) * 1e-9; }

// Everything both cases share: namespaces, configuration, the processes, the observer.
class LearnerNetns : public ::testing::Test {
 protected:
  void learn_ride_out_an_outage_and_resume();
  // Returns false (and the test has been skipped or failed) when it cannot run.
  bool bring_up(Discovery discovery) {
    if (geteuid() != 0) {
      skip_ = "needs root (ip netns, veth)";
      return false;
    }
    gate_ = std::make_unique<OneLoopAtATime>();
    if (!gate_->free()) {
      skip_ = "another closed loop (bin/exo_can_io) kept running for 8 minutes";
      return false;
    }
    net_ = std::make_unique<Netns>();
    if (!net_->ok()) {
      skip_ = "ip netns refused: " + net_->error();
      return false;
    }
    t0_ = rt::now_ns();
    rig_ = std::make_unique<Rig>(*net_, discovery);
    enter_ = std::make_unique<EnterNetns>(net_->rt);
    if (!enter_->ok()) {
      ADD_FAILURE() << "setns into " << net_->rt << " failed";
      return false;
    }
    if (discovery == Discovery::kServer) {
      procs_.push_back(rig_->start_server());
      std::this_thread::sleep_for(500ms);
    }
    procs_.push_back(rig_->start_rt(EXO_SIM_BIN, "sim"));
    procs_.push_back(rig_->start_rt(EXO_CAN_IO_BIN, "can_io"));
    procs_.push_back(rig_->start_rt(EXO_GAIT_PHASE_BIN, "gait_phase"));
    procs_.push_back(rig_->start_rt(EXO_TRAJECTORY_BIN, "trajectory"));
    procs_.push_back(rig_->start_rt(EXO_IMPEDANCE_BIN, "impedance"));
    obs_ = std::make_unique<Observer>(rig_->observer_dds());
    // Up: commands in impedance mode.
    const bool up = run_until(*obs_, seen_, 40s, [&] { return seen_.impedance_commands > 100; });
    if (!up) {
      ADD_FAILURE() << "no JointCommand in impedance mode; exo_impedance log:\n"
                    << rig_->log("impedance") << "\nexo_trajectory log:\n"
                    << rig_->log("trajectory");
      return false;
    }
    std::printf("[%5.1f s] loop up (impedance mode)\n", seconds_since(t0_));
    // The learner joins the running loop, as on a second host that comes up later.
    procs_.push_back(rig_->start_learner());
    return true;
  }

  // Learning across the link: `n` updates in the learner's progress and exo_trajectory running
  // the learner's policies on both legs.
  bool wait_learning(std::size_t n, std::chrono::seconds timeout) {
    const bool ok = run_until(*obs_, seen_, timeout, [&] {
      return rig_->updates() >= n && seen_.policy_id[0] != 0 && seen_.policy_id[1] != 0;
    });
    std::printf("[%5.1f s] learner updates %zu, DesiredTrajectory policy_id %u/%u\n",
                seconds_since(t0_), rig_->updates(), seen_.policy_id[0], seen_.policy_id[1]);
    if (!ok) {
      ADD_FAILURE() << "no learning across the link; exo_learner log:\n"
                    << rig_->log("learner") << "\nexo_trajectory log:\n"
                    << rig_->log("trajectory") << "\n"
                    << status_text("exo_trajectory") << status_text("exo_gait_phase")
                    << net_->sockets_and_counters();
    }
    return ok;
  }

  // A service's newest ServiceStatus as text (state, message, every counter).
  std::string status_text(const std::string& name) const {
    const auto it = seen_.status.find(name);
    if (it == seen_.status.end()) return name + ": no ServiceStatus seen\n";
    const exo::ServiceStatus& st = it->second;
    std::string out = name + ": state " + std::to_string(static_cast<int>(st.state())) +
                      " message \"" + std::string(st.message().c_str()) + "\"\n ";
    for (const exo::NamedCounter& c : st.counters()) {
      out += " " + std::string(c.name().c_str()) + "=" + std::to_string(c.value());
    }
    return out + "\n";
  }

  // Packets per second on lo and the veth of the real-time namespace over `d`.
  void print_and_check_packet_rates(std::chrono::seconds d) {
    const std::uint64_t lo0 = net_->packets(net_->rt, "lo", "tx_packets");
    const std::uint64_t vtx0 = net_->packets(net_->rt, net_->veth_rt, "tx_packets");
    const std::uint64_t vrx0 = net_->packets(net_->rt, net_->veth_rt, "rx_packets");
    seen_.new_window();
    run_for(*obs_, seen_, d);
    const double s = static_cast<double>(std::chrono::seconds(d).count());
    const double lo = static_cast<double>(net_->packets(net_->rt, "lo", "tx_packets") - lo0) / s;
    const double vtx =
        static_cast<double>(net_->packets(net_->rt, net_->veth_rt, "tx_packets") - vtx0) / s;
    const double vrx =
        static_cast<double>(net_->packets(net_->rt, net_->veth_rt, "rx_packets") - vrx0) / s;
    const double commands = static_cast<double>(seen_.commands) / s;
    std::printf(
        "[%5.1f s] real-time namespace: lo %.1f packets/s, veth tx %.1f rx %.1f packets/s, "
        "JointCommands seen %.0f/s\n",
        seconds_since(t0_), lo, vtx, vrx, commands);
    // Five 1 kHz topics between the local processes: over UDP they would be thousands of
    // packets a second on lo; on shared memory lo carries (almost) nothing.
    EXPECT_GT(commands, 900.0) << "the loop does not run at 1 kHz";
    EXPECT_LT(lo, 100.0) << "real-time topics go over UDP between the local processes";
    EXPECT_LT(vtx, 300.0) << "real-time topics go over the link to the learner";
  }

  void TearDown() override {
    // SIGTERM (clean DDS shutdown, shared-memory files removed), learner first; whatever does
    // not stop is killed by the Process destructors.
    for (auto it = procs_.rbegin(); it != procs_.rend(); ++it) it->kill(SIGTERM);
    for (auto& p : procs_) (void)p.wait(5s);
    obs_.reset();
    procs_.clear();
    enter_.reset();
    rig_.reset();
    net_.reset();
    gate_.reset();
  }

  std::unique_ptr<OneLoopAtATime> gate_;
  std::unique_ptr<Netns> net_;
  std::unique_ptr<Rig> rig_;
  std::unique_ptr<EnterNetns> enter_;
  std::vector<Process> procs_;
  std::unique_ptr<Observer> obs_;
  Seen seen_;
  std::string skip_;
  std::int64_t t0_ = 0;
};

// Learning across the link; an 8 s outage the loop rides out on the last accepted policy;
// learning resumes. Called by the tests below once the system is up.
void LearnerNetns::learn_ride_out_an_outage_and_resume() {
  ASSERT_TRUE(wait_learning(2, 50s));
  print_and_check_packet_rates(4s);

  // Baseline: 8 s with the link up, measured exactly as the outage is.
  run_until(*obs_, seen_, 3s, [&] {
    for (const char* name : kLoop) {
      if (seen_.status.count(name) == 0) return false;
    }
    return true;
  });
  for (const char* name : kLoop) ASSERT_EQ(seen_.status.count(name), 1u) << "no status of " << name;
  const std::int64_t baseline_ns = rt::now_ns();
  const std::map<std::string, exo::ServiceStatus> baseline = seen_.status;
  seen_.new_window();
  run_for(*obs_, seen_, 8s);
  const std::uint64_t max_step_baseline = seen_.max_command_seq_step;
  const double impedance_baseline =
      seen_.commands == 0
          ? 0.0
          : static_cast<double>(seen_.impedance_commands) / static_cast<double>(seen_.commands);
  const double max_interval_baseline_ms = static_cast<double>(seen_.max_command_interval_ns) * 1e-6;
  const std::map<std::string, exo::ServiceStatus> before = seen_.status;
  const std::size_t updates_before = rig_->updates();
  const std::uint32_t policy_before = seen_.max_policy_id;

  // Link down for 8 s (the learner's end: its host is gone for the real-time side).
  ASSERT_TRUE(net_->set_link(false));
  const std::int64_t down_ns = rt::now_ns();
  std::printf("[%5.1f s] link down (updates so far %zu, newest policy %u)\n", seconds_since(t0_),
              updates_before, policy_before);
  seen_.new_window();
  run_for(*obs_, seen_, 8s);
  const double down_s = seconds_since(down_ns);
  const std::uint64_t commands_down = seen_.commands;
  const std::uint64_t impedance_down = seen_.impedance_commands;
  const std::uint64_t max_step_down = seen_.max_command_seq_step;
  const double max_interval_ms = static_cast<double>(seen_.max_command_interval_ns) * 1e-6;
  const std::size_t updates_down = rig_->updates();
  const std::array<std::uint32_t, 2> policy_down = seen_.policy_id;
  const std::map<std::string, exo::ServiceStatus> during = seen_.status;  // link still down
  const std::int64_t up_ns = rt::now_ns();
  ASSERT_TRUE(net_->set_link(true));
  std::printf(
      "[%5.1f s] link up after %.1f s: %llu JointCommands (%llu impedance mode) seen, largest seq "
      "step %llu, largest interval %.1f ms; updates during the outage %zu; policy_id %u/%u\n",
      seconds_since(t0_), down_s, static_cast<unsigned long long>(commands_down),
      static_cast<unsigned long long>(impedance_down),
      static_cast<unsigned long long>(max_step_down), max_interval_ms,
      updates_down - updates_before, policy_down[0], policy_down[1]);
  std::printf(
      "  longest gap between JointCommands seen by this observer: %.1f ms during the outage, "
      "%.1f ms in the baseline (seq step %llu, baseline %llu)\n",
      max_interval_ms, max_interval_baseline_ms, static_cast<unsigned long long>(max_step_down),
      static_cast<unsigned long long>(max_step_baseline));
  // The loop kept running, in impedance mode, on the learner's last policy.
  EXPECT_GT(static_cast<double>(commands_down), 850.0 * down_s) << "the loop did not keep running";
  // In impedance mode for 97 % of the commands, or, on a machine loaded enough for the
  // controller to hold (trajectory late) at times with the link up, no more than 2 points
  // below the same run's baseline.
  const double impedance_outage =
      commands_down == 0 ? 0.0
                         : static_cast<double>(impedance_down) / static_cast<double>(commands_down);
  std::printf("  impedance mode: %.1f %% of the commands in the baseline, %.1f %% in the outage\n",
              100 * impedance_baseline, 100 * impedance_outage);
  EXPECT_GE(impedance_outage, std::min(0.97, impedance_baseline - 0.02))
      << "the controller left impedance mode";
  EXPECT_NE(policy_down[0], 0u);
  EXPECT_NE(policy_down[1], 0u) << "exo_trajectory dropped the learner's policy";

  // Deadline misses: the outage must add none. This 2-core VM misses 3 ms deadlines at a
  // background rate with the link up too (docs/performance.md, bench_timer_jitter), so "none
  // added" is checked against the baseline window of the same length: over the four loop
  // services, the median misses per status period during the outage may not exceed twice the
  // baseline's plus 40/s, and the samples lost between them (seq gaps) twice the baseline's plus
  // 50. A loop blocked or starved by the link (a thread waiting on the learner's writer, the
  // link's threads outranking the loop's) misses its 3 ms deadlines in every period, hundreds
  // a second, and loses samples: both fail. (Measured before the link's threads ran
  // SCHED_OTHER: 62.6/s against 6.1/s, and 4389 seq gaps against 0.) The allowance was 10/s
  // until session 9: the VM's own noise changes between two 8 s windows by more than that
  // (13.0/s baseline against 47.0/s outage with 0 seq gaps in one run here, 0.0 against 2.0 in
  // the next, 27.0 against 7.0 in another; 77 against 109 in a CI run): docs/reliability.md.
  double median_baseline = 0.0, median_outage = 0.0;
  std::uint64_t gaps_baseline = 0, gaps_outage = 0;
  for (const char* name : kLoop) {
    const exo::ServiceStatus& b0 = baseline.at(name);
    const exo::ServiceStatus& b1 = before.at(name);
    const exo::ServiceStatus& o1 = during.at(name);
    const double mb = median_misses_per_s(seen_, name, baseline_ns, down_ns);
    const double mo = median_misses_per_s(seen_, name, down_ns, up_ns);
    median_baseline += mb;
    median_outage += mo;
    gaps_baseline += b1.seq_gaps() - b0.seq_gaps();
    gaps_outage += o1.seq_gaps() - b1.seq_gaps();
    std::printf(
        "  %-15s deadline misses: baseline +%llu in %.1f s (median %.1f/s), outage +%llu in "
        "%.1f s (median %.1f/s); seq_gaps baseline +%llu, outage +%llu; state %d\n",
        name, static_cast<unsigned long long>(b1.deadline_misses() - b0.deadline_misses()),
        static_cast<double>(b1.stamp_ns() - b0.stamp_ns()) * 1e-9, mb,
        static_cast<unsigned long long>(o1.deadline_misses() - b1.deadline_misses()),
        static_cast<double>(o1.stamp_ns() - b1.stamp_ns()) * 1e-9, mo,
        static_cast<unsigned long long>(b1.seq_gaps() - b0.seq_gaps()),
        static_cast<unsigned long long>(o1.seq_gaps() - b1.seq_gaps()),
        static_cast<int>(o1.state()));
    // Active through the outage as through the baseline: the share of status samples that
    // say active (one sample is not enough: a loaded VM puts exo_impedance in its hold for a
    // late trajectory now and then, link or not) at least 75 % (6 of the 8 at the deployed
    // 1 s period), or no more than 25 points below the baseline's.
    const double ab = active_fraction(seen_, name, baseline_ns, down_ns);
    const double ao = active_fraction(seen_, name, down_ns, up_ns);
    std::printf(
        "  %-15s active in %.0f %% of the status samples in the baseline, %.0f %% in the "
        "outage\n",
        name, 100 * ab, 100 * ao);
    EXPECT_GE(ao, std::min(0.75, ab - 0.25)) << name << " left its active state in the outage";
  }
  for (const char* c : {"late_commands", "watchdog_trips", "safe_entries"}) {
    const auto b0 = counter_of(baseline.at("exo_can_io"), c);
    const auto b1 = counter_of(before.at("exo_can_io"), c);
    const auto o1 = counter_of(during.at("exo_can_io"), c);
    if (b0 && b1 && o1) {
      std::printf("  exo_can_io %s: baseline +%llu, outage +%llu\n", c,
                  static_cast<unsigned long long>(*b1 - *b0),
                  static_cast<unsigned long long>(*o1 - *b1));
    }
  }
  std::printf(
      "  the loop: median deadline misses %.1f/s baseline, %.1f/s outage; seq gaps %llu "
      "baseline, %llu outage\n",
      median_baseline, median_outage, static_cast<unsigned long long>(gaps_baseline),
      static_cast<unsigned long long>(gaps_outage));
  EXPECT_LE(median_outage, 2.0 * median_baseline + 40.0) << "the outage added deadline misses";
  EXPECT_LE(gaps_outage, 2 * gaps_baseline + 50) << "the outage lost samples in the loop";

  // Learning resumes: more updates, and exo_trajectory runs newer policies.
  const bool resumed = run_until(*obs_, seen_, 50s, [&] {
    return rig_->updates() >= updates_down + 2 && seen_.max_policy_id > policy_before;
  });
  std::printf("[%5.1f s] after the outage: updates %zu (+%zu since link up), newest policy %u\n",
              seconds_since(t0_), rig_->updates(), rig_->updates() - updates_down,
              seen_.max_policy_id);
  EXPECT_TRUE(resumed) << "learning did not resume after the link came back; exo_learner log:\n"
                       << rig_->log("learner");
  if (auto it = seen_.status.find("exo_gait_phase"); it != seen_.status.end()) {
    if (auto m = counter_of(it->second, "models_accepted")) {
      std::printf("  exo_gait_phase IntentModels accepted: %llu\n",
                  static_cast<unsigned long long>(*m));
    }
  }
  std::printf("[%5.1f s] done\n", seconds_since(t0_));
}

// With unicast initial peers. This failed to discover in about 1 run of 5 (sessions 3-5)
// until the cause was found: the learner starts within a second of the veth coming up, before
// the kernel reports its carrier, and Fast DDS 2.9, which skips interfaces that are not
// IFF_RUNNING, then advertised only 127.0.0.1 (captured: the learner's DATA(p) carried
// 127.0.0.1 locators and the loopback host id 0x7f01); the real-time side drops loopback
// locators of another host, so the learner reached it but it never reached the learner. A
// participant for other hosts now waits for a running interface (dds/network_wait.hpp); this
// test starts the learner that early on purpose.
TEST_F(LearnerNetns, LearnsAcrossTheLinkTheLoopRidesOutAnOutageAndLearningResumes) {
  if (!bring_up(Discovery::kInitialPeers)) {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    return;
  }
  learn_ride_out_an_outage_and_resume();
}

// fast-discovery-server in the real-time namespace; the learner and the two learner-link
// participants are its clients. (It first failed twice over: the server crashed on our
// TypeObjects, and a whitelisted client on the server's host needs loopback; participant.cpp.)
TEST_F(LearnerNetns, WithADiscoveryServerLearnsTheLoopRidesOutAnOutageAndLearningResumes) {
  if (!bring_up(Discovery::kServer)) {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    return;
  }
  learn_ride_out_an_outage_and_resume();
}

}  // namespace
}  // namespace exo
