#pragma once
/// Two network namespaces joined by a veth pair, for the process tests of "another host"
/// (exo_learner's link, exo_monitor from another host): Netns makes and deletes them, EnterNetns
/// moves the calling thread into one, OneLoopAtATime keeps a second closed loop off this 2-core
/// machine meanwhile. Only addresses created inside the namespaces are used.

#include <fcntl.h>
#include <sched.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "process.hpp"

namespace exo::test {

inline std::string ip_binary() {
  for (const char* p : {"/usr/sbin/ip", "/sbin/ip", "/usr/bin/ip", "/bin/ip"}) {
    if (access(p, X_OK) == 0) return p;
  }
  return "";
}

// Only one closed loop at a time on this 2-core machine: waits while another one runs
// (someone else's test or deploy/run.sh), and serialises this binary's own test cases.
class OneLoopAtATime {
 public:
  OneLoopAtATime() {
    lock_fd_ = open("/tmp/exo_netns_test.lock", O_RDWR | O_CREAT | O_CLOEXEC, 0666);
    if (lock_fd_ >= 0) (void)flock(lock_fd_, LOCK_EX);
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(480);
    while (std::chrono::steady_clock::now() < until) {
      if (test::run_command({"/usr/bin/pgrep", "-f", "bin/exo_can_io"}, std::chrono::seconds(5))
              .exit_code != 0) {
        free_ = true;
        return;
      }
      std::this_thread::sleep_for(std::chrono::seconds(1));
    }
  }
  ~OneLoopAtATime() {
    if (lock_fd_ >= 0) close(lock_fd_);  // releases the lock
  }
  OneLoopAtATime(const OneLoopAtATime&) = delete;
  OneLoopAtATime& operator=(const OneLoopAtATime&) = delete;
  bool free() const { return free_; }

 private:
  int lock_fd_ = -1;
  bool free_ = false;
};

// Two namespaces ("rt": the real-time host, "ln": the learner's host), a veth pair between
// them, one /24 of addresses created inside them; all of it deleted again on destruction.
class Netns {
 public:
  std::string ip, rt, ln, veth_rt, veth_ln, rt_addr, ln_addr;

  Netns() {
    ip = ip_binary();
    if (ip.empty()) {
      error_ = "no ip(8) binary";
      return;
    }
    const std::string pid = std::to_string(getpid());
    rt = "exo_rt_" + pid;
    ln = "exo_ln_" + pid;
    veth_rt = "exr" + pid;  // interface names: at most 15 characters
    veth_ln = "exl" + pid;
    const std::string net = "10.77." + std::to_string(getpid() % 250 + 1) + ".";
    rt_addr = net + "1";
    ln_addr = net + "2";
    if (!step({"netns", "add", rt})) return;
    rt_made_ = true;
    if (!step({"netns", "add", ln})) return;
    ln_made_ = true;
    ok_ = step({"link", "add", veth_rt, "netns", rt, "type", "veth", "peer", "name", veth_ln,
                "netns", ln}) &&
          step({"-n", rt, "addr", "add", rt_addr + "/24", "dev", veth_rt}) &&
          step({"-n", ln, "addr", "add", ln_addr + "/24", "dev", veth_ln}) &&
          step({"-n", rt, "link", "set", "lo", "up"}) &&
          step({"-n", ln, "link", "set", "lo", "up"}) &&
          step({"-n", rt, "link", "set", veth_rt, "up"}) &&
          step({"-n", ln, "link", "set", veth_ln, "up"});
  }
  ~Netns() {
    // Deleting a namespace destroys the veth end inside it (and with it the pair).
    if (ln_made_) (void)test::run_command({ip, "netns", "del", ln}, std::chrono::seconds(10));
    if (rt_made_) (void)test::run_command({ip, "netns", "del", rt}, std::chrono::seconds(10));
  }
  Netns(const Netns&) = delete;
  Netns& operator=(const Netns&) = delete;

  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

  // argv run inside namespace `ns` (ip netns exec execs it: the pid is the program's).
  std::vector<std::string> in(const std::string& ns, std::vector<std::string> argv) const {
    std::vector<std::string> out = {ip, "netns", "exec", ns};
    out.insert(out.end(), argv.begin(), argv.end());
    return out;
  }
  bool set_link(bool up) const {
    return test::run_command({ip, "-n", ln, "link", "set", veth_ln, up ? "up" : "down"},
                             std::chrono::seconds(10))
               .exit_code == 0;
  }
  // A packet counter of an interface in namespace `ns` ("tx_packets", "rx_packets").
  // For a failure message: the UDP sockets and the UDP and veth counters of both namespaces.
  std::string sockets_and_counters() const {
    std::string out;
    for (const auto& [ns, dev] : {std::pair{rt, veth_rt}, std::pair{ln, veth_ln}}) {
      out += "--- " + ns + ": ss -uanp\n" +
             test::run_command(in(ns, {"ss", "-uanp"}), std::chrono::seconds(10)).output;
      out += "--- " + ns + ": nstat -az Udp*\n" +
             test::run_command(in(ns, {"nstat", "-asz", "Udp*"}), std::chrono::seconds(10)).output;
      out += "--- " + ns + ": " + dev + " tx/rx packets " +
             std::to_string(packets(ns, dev, "tx_packets")) + "/" +
             std::to_string(packets(ns, dev, "rx_packets")) + "\n";
    }
    return out;
  }

  std::uint64_t packets(const std::string& ns, const std::string& dev,
                        const std::string& which) const {
    const test::RunResult r =
        test::run_command(in(ns, {"cat", "/sys/class/net/" + dev + "/statistics/" + which}),
                          std::chrono::seconds(10));
    return r.exit_code == 0 ? std::stoull(r.output) : 0;
  }

 private:
  bool step(std::vector<std::string> args) {
    args.insert(args.begin(), ip);
    const test::RunResult r = test::run_command(args, std::chrono::seconds(10));
    if (r.exit_code == 0) return true;
    std::string cmd;
    for (const std::string& a : args) cmd += a + " ";
    error_ = cmd + "-> exit " + std::to_string(r.exit_code) + ": " + r.output;
    return false;
  }

  bool ok_ = false, rt_made_ = false, ln_made_ = false;
  std::string error_;
};

// The calling thread (the test's main thread) in the real-time namespace until destruction;
// the Fast DDS threads of a participant created meanwhile inherit it.
class EnterNetns {
 public:
  explicit EnterNetns(const std::string& name) {
    self_ = open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
    const int fd = open(("/var/run/netns/" + name).c_str(), O_RDONLY | O_CLOEXEC);
    ok_ = self_ >= 0 && fd >= 0 && setns(fd, CLONE_NEWNET) == 0;
    if (fd >= 0) close(fd);
  }
  ~EnterNetns() {
    if (self_ >= 0) {
      if (ok_) (void)setns(self_, CLONE_NEWNET);
      close(self_);
    }
  }
  EnterNetns(const EnterNetns&) = delete;
  EnterNetns& operator=(const EnterNetns&) = delete;
  bool ok() const { return ok_; }

 private:
  int self_ = -1;
  bool ok_ = false;
};

}  // namespace exo::test
