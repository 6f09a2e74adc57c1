// The two-host deployment as installed (issue 9): deploy/systemd/install.sh renders the units,
// the site files and the configuration of a real-time host on the simulator (role sim) and of a
// learning host (role learning); systemd-analyze verifies the units; then every service runs
// from its unit's own ExecStart, EnvironmentFile and start order (each waits for the previous
// one's READY=1 on a NOTIFY_SOCKET of the test's, as Type=notify does), the real-time host in
// one network namespace and the learning host in the other, joined by a veth pair.
//
// Checked: the installed exo_can_io gives no torque before the operator's re-arm (the unit's
// ExecReload, SIGUSR2) and torque after it; the learner learns across the link; exo_can_io
// killed and started again (Restart=on-failure) gives no torque again until the next re-arm;
// every service stops with exit 0 in the reverse order. Skips when not root, when `ip netns` is
// refused, or without systemd-analyze.

#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "ground_truth_csv.hpp"
#include "loop_rig.hpp"
#include "netns.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using test::EnterNetns;
using test::Netns;
using test::OneLoopAtATime;
using test::Process;
using test::read_file;
using test::run_command;
using namespace std::chrono_literals;

// One key of a rendered unit file ("" when absent): the last `Key=` line's value.
std::string unit_value(const std::string& unit_text, const std::string& key) {
  std::istringstream in(unit_text);
  std::string value;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + "=", 0) == 0) value = line.substr(key.size() + 1);
  }
  return value;
}

std::vector<std::string> words(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

// KEY=VALUE lines of an environment file (comments and blank lines skipped).
std::map<std::string, std::string> env_file(const std::string& path) {
  std::map<std::string, std::string> env;
  std::istringstream in(read_file(path));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq != std::string::npos) env[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return env;
}

// A datagram socket standing in for systemd's notification socket.
class NotifySocket {
 public:
  explicit NotifySocket(std::string path) : path_(std::move(path)) {
    std::remove(path_.c_str());
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path_.c_str());
    ok_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0;
  }
  ~NotifySocket() {
    if (fd_ >= 0) ::close(fd_);
    std::remove(path_.c_str());
  }
  NotifySocket(const NotifySocket&) = delete;
  NotifySocket& operator=(const NotifySocket&) = delete;
  bool ok() const { return ok_; }
  const std::string& path() const { return path_; }
  // True when `message` arrives within `timeout`.
  bool wait_for(const std::string& message, std::chrono::milliseconds timeout) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    char buf[512];
    while (std::chrono::steady_clock::now() < until) {
      const ssize_t n = ::recv(fd_, buf, sizeof buf, MSG_DONTWAIT);
      if (n > 0 && std::string(buf, static_cast<std::size_t>(n)).find(message) == 0) return true;
      if (n <= 0) std::this_thread::sleep_for(20ms);
    }
    return false;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool ok_ = false;
};

// One installed host: where install.sh put it, and its units.
struct Host {
  std::string base, conf, units, state;
  explicit Host(const std::string& dir)
      : base(dir), conf(dir + "/etc/exo"), units(dir + "/units"), state(dir + "/state") {}
  std::vector<std::string> install_args(const std::string& role) const {
    return {"/bin/bash", std::string(EXO_SOURCE_DIR) + "/deploy/systemd/install.sh",
            "--role",    role,
            "--bindir",  EXO_BIN_DIR,
            "--no-copy", "--confdir",
            conf,        "--unitdir",
            units,       "--statedir",
            state,       "--user",
            "root"};
  }
  std::string unit(const std::string& name) const { return read_file(units + "/" + name); }
};

// A service started as systemd would from its unit: EnvironmentFile, ExecStart with ${VAR}
// expanded, NOTIFY_SOCKET, inside a namespace; returns once it said READY=1.
struct Started {
  std::unique_ptr<Process> process;
  std::string log;
};

class DeployTwoHosts : public ::testing::Test {
 protected:
  std::optional<Started> start(const Netns& net, const std::string& ns, const Host& host,
                               const std::string& unit_name) {
    const std::string text = host.unit(unit_name);
    std::map<std::string, std::string> env = env_file(unit_value(text, "EnvironmentFile"));
    std::vector<std::string> argv = net.in(ns, {"/usr/bin/env"});
    for (const auto& [k, v] : env) argv.push_back(k + "=" + v);
    NotifySocket notify(host.base + "/notify_" + unit_name);
    if (!notify.ok()) {
      ADD_FAILURE() << "no notify socket " << notify.path();
      return std::nullopt;
    }
    argv.push_back("NOTIFY_SOCKET=" + notify.path());
    for (std::string w : words(unit_value(text, "ExecStart"))) {
      for (const auto& [k, v] : env) {
        const std::string var = "${" + k + "}";
        for (auto at = w.find(var); at != std::string::npos; at = w.find(var))
          w.replace(at, var.size(), v);
      }
      argv.push_back(w);
    }
    Started s;
    s.log = host.base + "/" + unit_name + ".log";
    s.process = std::make_unique<Process>(argv, s.log);
    if (!notify.wait_for("READY=1", 30s)) {
      ADD_FAILURE() << unit_name << " never said READY=1:\n" << read_file(s.log);
      return std::nullopt;
    }
    return s;
  }

  // exo_can_io's newest status as the test's observer (in the real-time namespace) sees it.
  static std::optional<exo::ServiceStatus> io_status(test::Observer& obs, test::Seen& seen,
                                                     std::chrono::milliseconds for_how_long) {
    test::run_for(obs, seen, for_how_long);
    const auto it = seen.status.find("exo_can_io");
    if (it == seen.status.end()) return std::nullopt;
    return it->second;
  }
};

TEST_F(DeployTwoHosts, InstalledUnitsRunTheLoopAndTheLearnerInTwoNamespacesSafely) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root (ip netns, veth)";
  if (access("/usr/bin/systemd-analyze", X_OK) != 0)
    GTEST_SKIP() << "no /usr/bin/systemd-analyze to verify the units with";
  OneLoopAtATime gate;
  if (!gate.free()) GTEST_SKIP() << "another closed loop (bin/exo_can_io) kept running";
  Netns net;
  if (!net.ok()) GTEST_SKIP() << "ip netns refused: " << net.error();

  const std::string dir = "/tmp/exo_deploy_two_host_" + std::to_string(getpid());
  std::filesystem::remove_all(dir);
  const Host rt_host(dir + "/rt"), ln_host(dir + "/ln");
  const std::string domain = std::to_string(test::unique_domain_id());
  for (const auto& [host, role] : {std::pair{&rt_host, "sim"}, std::pair{&ln_host, "learning"}}) {
    std::vector<std::string> args = host->install_args(role);
    args.insert(args.end(),
                {"--domain", domain, "--rt-addr", net.rt_addr, "--learner-addr", net.ln_addr});
    const test::RunResult r = run_command(args, 60s);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    std::printf("install.sh --role %s:\n%s", role, r.output.c_str());
    // systemd's own check of the rendered units: no error, no warning.
    std::vector<std::string> verify = {"/usr/bin/systemd-analyze", "verify", "--man=no"};
    for (const auto& e : std::filesystem::directory_iterator(host->units))
      verify.push_back(e.path().string());
    const test::RunResult v = run_command(verify, 60s);
    EXPECT_EQ(v.exit_code, 0) << v.output;
    EXPECT_EQ(v.output, "") << "systemd-analyze verify on the " << role << " units:\n" << v.output;
  }
  // The restart policy of exo_can_io and what makes it safe.
  const std::string io_unit = rt_host.unit("exo-can-io.service");
  EXPECT_EQ(unit_value(io_unit, "Restart"), "on-failure");
  EXPECT_EQ(unit_value(io_unit, "ExecReload"), "/bin/kill -USR2 $MAINPID");
  EXPECT_EQ(unit_value(io_unit, "RestartPreventExitStatus"), "2");
  EXPECT_NE(read_file(rt_host.conf + "/config/can_io.yaml").find("    rearm: explicit_at_start\n"),
            std::string::npos);

  // The real-time host, in the order of the units' After=.
  std::map<std::string, Started> rt;
  for (const char* unit : {"exo-sim.service", "exo-can-io.service", "exo-gait-phase.service",
                           "exo-trajectory.service", "exo-impedance.service"}) {
    std::optional<Started> s = start(net, net.rt, rt_host, unit);
    ASSERT_TRUE(s.has_value()) << unit;
    rt[unit] = std::move(*s);
  }
  std::unique_ptr<EnterNetns> enter = std::make_unique<EnterNetns>(net.rt);
  ASSERT_TRUE(enter->ok());
  test::Observer obs(std::stoi(domain));
  test::Seen seen;

  // Before the operator's re-arm: commands in impedance mode arrive, exo_can_io holds.
  bool commanding = false;
  for (int i = 0; i < 100 && !commanding; ++i) {
    test::run_for(obs, seen, 100ms);
    commanding = std::count_if(seen.commands.begin(), seen.commands.end(), [](const auto& c) {
                   return c.second.mode == exo::MODE_IMPEDANCE;
                 }) > 200;
  }
  ASSERT_TRUE(commanding) << "no JointCommands in impedance mode; exo_impedance log:\n"
                          << read_file(rt["exo-impedance.service"].log);
  std::optional<exo::ServiceStatus> io = io_status(obs, seen, 2s);
  ASSERT_TRUE(io.has_value()) << "no status of exo_can_io";
  EXPECT_NE(io->state(), exo::STATE_ACTIVE) << "exo_can_io armed without the operator's re-arm";
  EXPECT_EQ(test::counter_of(*io, "rearms").value_or(99), 0u);
  std::printf("before the re-arm: exo_can_io state %d, %zu JointCommands seen\n",
              static_cast<int>(io->state()), seen.commands.size());

  // systemctl reload exo-can-io: the unit's ExecReload with $MAINPID.
  auto reload = [&](const Started& s) {
    std::vector<std::string> argv = words(unit_value(io_unit, "ExecReload"));
    for (std::string& w : argv) {
      if (w == "$MAINPID") w = std::to_string(s.process->pid());
    }
    return run_command(argv, 10s).exit_code;
  };
  const std::int64_t reload1_ns = rt::now_ns();
  ASSERT_EQ(reload(rt["exo-can-io.service"]), 0);
  bool active = false;
  for (int i = 0; i < 30 && !active; ++i) {
    io = io_status(obs, seen, 100ms);
    active = io && io->state() == exo::STATE_ACTIVE;
  }
  EXPECT_TRUE(active) << "exo_can_io not operational within 3 s of the re-arm";

  // The learning host: exo_learner from its unit, in the other namespace.
  std::optional<Started> learner = start(net, net.ln, ln_host, "exo-learner.service");
  ASSERT_TRUE(learner.has_value());
  const std::string progress = ln_host.state + "/learner/progress.jsonl";
  auto updates = [&] {
    std::ifstream in(progress);
    std::size_t n = 0;
    for (std::string l; std::getline(in, l);) n += l.empty() ? 0 : 1;
    return n;
  };
  const auto learn_until = std::chrono::steady_clock::now() + 90s;
  while (updates() < 2 && std::chrono::steady_clock::now() < learn_until)
    test::run_for(obs, seen, 500ms);
  std::printf("learner updates across the link: %zu; newest DesiredTrajectory policy %u\n",
              updates(), seen.desired_policy.empty() ? 0u : seen.desired_policy.rbegin()->second);
  EXPECT_GE(updates(), 2u) << "exo_learner log:\n" << read_file(learner->log);
  EXPECT_FALSE(seen.desired_policy.empty());
  if (!seen.desired_policy.empty()) {
    EXPECT_NE(seen.desired_policy.rbegin()->second, 0u)
        << "exo_trajectory does not run the learner's policy";
  }

  // exo_can_io dies; systemd (Restart=on-failure) starts it again: no torque until re-armed.
  const std::int64_t kill_ns = rt::now_ns();
  rt["exo-can-io.service"].process->kill(SIGKILL);
  (void)rt["exo-can-io.service"].process->wait(5s);
  std::optional<Started> again = start(net, net.rt, rt_host, "exo-can-io.service");
  ASSERT_TRUE(again.has_value());
  const std::int64_t restarted_ns = rt::now_ns();
  rt["exo-can-io.service"] = std::move(*again);
  seen.status.erase("exo_can_io");
  io = io_status(obs, seen, 3s);
  ASSERT_TRUE(io.has_value()) << "no status of the restarted exo_can_io";
  EXPECT_NE(io->state(), exo::STATE_ACTIVE) << "the restarted exo_can_io armed by itself";
  const std::int64_t reload2_ns = rt::now_ns();
  ASSERT_EQ(reload(rt["exo-can-io.service"]), 0);
  active = false;
  for (int i = 0; i < 30 && !active; ++i) {
    io = io_status(obs, seen, 100ms);
    active = io && io->state() == exo::STATE_ACTIVE;
  }
  EXPECT_TRUE(active) << "the restarted exo_can_io not operational within 3 s of the re-arm";
  test::run_for(obs, seen, 1s);

  // Stop: the learner, then the real-time host in the reverse order of the start.
  learner->process->kill(SIGTERM);
  EXPECT_EQ(learner->process->wait(15s), 0) << read_file(learner->log);
  for (const char* unit : {"exo-impedance.service", "exo-trajectory.service",
                           "exo-gait-phase.service", "exo-can-io.service", "exo-sim.service"}) {
    rt[unit].process->kill(SIGTERM);
    EXPECT_EQ(rt[unit].process->wait(10s), 0) << unit << ":\n" << read_file(rt[unit].log);
  }
  enter.reset();

  // The drives' torque, from the simulator's ground truth (CLOCK_MONOTONIC is one clock for
  // both namespaces): zero from the start to the first re-arm, and from the restart to the
  // second; torque between them.
  const test::GroundTruthCsv truth(rt_host.state + "/logs/sim_truth.csv");
  ASSERT_GT(truth.rows(), 1000u);
  const std::vector<double>& mono = truth.column("mono_ns");
  static const char* kTau[] = {"tau_command_right_hip_nm", "tau_command_right_knee_nm",
                               "tau_command_left_hip_nm", "tau_command_left_knee_nm"};
  std::size_t before_rows = 0, before_nonzero = 0, armed_nonzero = 0, armed_rows = 0,
              restart_rows = 0, restart_nonzero = 0;
  double max_abs = 0;
  // While armed: how often and how long the drives had no torque (the gate's safe state for
  // stale commands on a loaded machine, or the controller's own zero).
  std::size_t zero_episodes = 0, zero_run = 0, longest_zero_run = 0;
  for (std::size_t i = 0; i < truth.rows(); ++i) {
    bool nonzero = false;
    for (const char* c : kTau) {
      const double v = truth.column(c)[i];
      nonzero = nonzero || v != 0.0;
      max_abs = std::max(max_abs, std::abs(v));
    }
    const auto t = static_cast<std::int64_t>(mono[i]);
    if (t < reload1_ns) {
      ++before_rows;
      before_nonzero += nonzero ? 1 : 0;
    } else if (t > reload1_ns + 500'000'000 && t < kill_ns) {
      ++armed_rows;
      armed_nonzero += nonzero ? 1 : 0;
      if (!nonzero) {
        zero_episodes += zero_run == 0 ? 1 : 0;
        longest_zero_run = std::max(longest_zero_run, ++zero_run);
      } else {
        zero_run = 0;
      }
    } else if (t > restarted_ns && t < reload2_ns) {
      ++restart_rows;
      restart_nonzero += nonzero ? 1 : 0;
    }
  }
  std::printf(
      "torque at the drives: before the re-arm %zu of %zu rows non-zero; armed %zu of %zu; "
      "after the restart, before the re-arm %zu of %zu; max |tau| %.1f N m\n",
      before_nonzero, before_rows, armed_nonzero, armed_rows, restart_nonzero, restart_rows,
      max_abs);
  std::printf("while armed: %zu episodes without torque, the longest %zu rows\n", zero_episodes,
              longest_zero_run);
  EXPECT_GT(before_rows, 1000u);
  EXPECT_EQ(before_nonzero, 0u) << "torque before the operator's re-arm";
  // Not all of it: on this VM the gate goes to its safe state for stale commands tens of
  // times a minute and re-arms after 20 good ones (52, 81 and 98 % of the rows with torque in three
  // runs here). A gate that stayed safe would give none.
  EXPECT_GT(armed_nonzero, armed_rows / 10) << "no torque once re-armed";
  EXPECT_GT(restart_rows, 1000u);
  EXPECT_EQ(restart_nonzero, 0u) << "torque after the restart before the operator's re-arm";
  EXPECT_LE(max_abs, 40.0) << "above the installed clamp";
  if (!HasFailure()) std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace exo
