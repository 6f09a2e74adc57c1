// The service skeleton as a user meets it: --help, --version, bad command lines and bad
// configuration files (exit code 2, one line naming the key), clean exit on SIGINT and SIGTERM.

#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "process.hpp"

namespace {

using exo::test::Process;
using exo::test::run_command;
using namespace std::chrono_literals;

std::string write_file(const std::string& name, const std::string& text) {
  const std::string path = "/tmp/exo_skeleton_test_" + std::to_string(getpid()) + "_" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(ServiceSkeleton, HelpExitsZeroAndDescribesConfig) {
  const auto r = run_command({PROBE_SERVICE, "--help"}, 10s);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--config FILE"), std::string::npos);
  EXPECT_NE(r.output.find("trivial: gain"), std::string::npos);
  EXPECT_NE(r.output.find("Exit codes"), std::string::npos);
  EXPECT_NE(r.output.find("--exit-after-s"), std::string::npos);
}

TEST(ServiceSkeleton, VersionExitsZero) {
  const auto r = run_command({PROBE_SERVICE, "--version"}, 10s);
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("probe_service "), std::string::npos);
}

TEST(ServiceSkeleton, UnknownArgumentExitsTwo) {
  const auto r = run_command({PROBE_SERVICE, "--frobnicate"}, 10s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("--frobnicate"), std::string::npos);
}

TEST(ServiceSkeleton, BadLogLevelExitsTwo) {
  const auto r = run_command({PROBE_SERVICE, "--log-level", "loud"}, 10s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("loud"), std::string::npos);
}

struct BadConfig {
  const char* label;
  const char* yaml;      // nullptr: the file does not exist
  const char* key_path;  // must appear in the error line
  const char* problem;
};

class ServiceSkeletonConfig : public ::testing::TestWithParam<BadConfig> {};

TEST_P(ServiceSkeletonConfig, ExitsTwoWithOneLineNamingTheKey) {
  const BadConfig& c = GetParam();
  const std::string path =
      c.yaml != nullptr ? write_file(c.label, c.yaml) : std::string("/nonexistent/exo/probe.yaml");
  const auto r = run_command({PROBE_SERVICE, "--config", path}, 20s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  const std::string expected_prefix = "config error: " + path + ": " + c.key_path + ": ";
  EXPECT_EQ(r.output.rfind(expected_prefix, 0), 0u) << r.output;
  EXPECT_NE(r.output.find(c.problem), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << "more than one line: " << r.output;
  if (c.yaml != nullptr) std::remove(path.c_str());
}

INSTANTIATE_TEST_SUITE_P(
    EveryKind, ServiceSkeletonConfig,
    ::testing::Values(
        BadConfig{"unknown_key", "no_such_key_anywhere: 1\n", "no_such_key_anywhere",
                  "unknown key"},
        BadConfig{"unknown_nested_key", "dds: {domian_id: 3}\n", "dds.domian_id", "unknown key"},
        BadConfig{"wrong_type", "trivial: {gain: high}\n", "trivial.gain", "expected a number"},
        BadConfig{"out_of_range", "trivial: {gain: 500}\n", "trivial.gain", "out of range"},
        BadConfig{"bad_enum", "dds: {transport: carrier_pigeon}\n", "dds.transport",
                  "not one of: shm, udp, both, profile"},
        BadConfig{"missing_required", "dds: {profile_name: rt}\n", "dds.profile_name",
                  "needs profile_file"},
        BadConfig{"bad_address", "dds: {initial_peers: [10.0.0.300]}\n", "dds.initial_peers[0]",
                  "not an IPv4 address"},
        BadConfig{"bad_syntax", "trivial: {gain: 1\n", "line 2", "bad YAML syntax"},
        BadConfig{"unreadable", nullptr, "<file>", "cannot read file"}),
    [](const auto& param_info) { return std::string(param_info.param.label); });

TEST(ServiceSkeleton, MissingRequiredKeyIsNamed) {
  // The probe has no required key of its own; a list of maps with a required entry is covered by
  // the config unit tests. Here: an rt setting that refers to a CPU this machine lacks.
  const std::string path = write_file("cpu", "rt: {cpu_affinity: [999]}\n");
  const auto r = run_command({PROBE_SERVICE, "--config", path}, 20s);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("rt.cpu_affinity[0]: CPU 999 does not exist"), std::string::npos)
      << r.output;
  std::remove(path.c_str());
}

// --site FILE (and `site:` in the file): the site's values fill in what the service's file
// leaves out; a value set differently in both, or a missing site file, is exit 2 with one line.
TEST(ServiceSkeleton, SiteFileFillsInAndAConflictExitsTwoNamingTheKey) {
  const int domain = exo::test::unique_domain_id();
  const std::string site =
      write_file("site.yaml", "dds: {domain_id: " + std::to_string(domain) + "}\n");
  const std::string own = write_file("own.yaml", "log: {level: info}\ndds: {transport: shm}\n");
  const auto r =
      run_command({PROBE_SERVICE, "--config", own, "--site", site, "--exit-after-s", "0.5"}, 20s);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("domain=" + std::to_string(domain) + " "), std::string::npos)
      << "the site's domain id was not used:\n"
      << r.output;

  const std::string conflict = write_file("conflict.yaml", "dds: {domain_id: 231}\n");
  const auto c = run_command({PROBE_SERVICE, "--config", conflict, "--site", site}, 20s);
  EXPECT_EQ(c.exit_code, 2) << c.output;
  EXPECT_EQ(c.output.rfind("config error: " + conflict + ": dds.domain_id: is 231 here and ", 0),
            0u)
      << c.output;
  EXPECT_NE(c.output.find(site), std::string::npos) << c.output;
  EXPECT_EQ(c.output.find('\n'), c.output.size() - 1) << "more than one line: " << c.output;

  const auto m =
      run_command({PROBE_SERVICE, "--config", own, "--site", "/nonexistent/site.yaml"}, 20s);
  EXPECT_EQ(m.exit_code, 2) << m.output;
  EXPECT_EQ(m.output.rfind("config error: <command line>: --site: '/nonexistent/site.yaml': ", 0),
            0u)
      << m.output;
  for (const std::string& f : {site, own, conflict}) std::remove(f.c_str());
}

// Under a Type=notify systemd unit: READY=1 once the loop runs, STOPPING=1 at the end, sent
// to $NOTIFY_SOCKET (here a datagram socket of the test's own).
TEST(ServiceSkeleton, TellsSystemdWhenActiveAndWhenStopping) {
  const std::string path = "/tmp/exo_skeleton_notify_" + std::to_string(getpid());
  std::remove(path.c_str());
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);
  const auto r = run_command({"/usr/bin/env", "NOTIFY_SOCKET=" + path, PROBE_SERVICE,
                              "--exit-after-s", "0.5", "--log-level", "warn"},
                             20s);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  std::vector<std::string> messages;
  char buf[256];
  for (;;) {
    const ssize_t n = ::recv(fd, buf, sizeof buf, MSG_DONTWAIT);
    if (n <= 0) break;
    messages.emplace_back(buf, static_cast<std::size_t>(n));
  }
  ::close(fd);
  std::remove(path.c_str());
  ASSERT_EQ(messages.size(), 2u) << r.output;
  EXPECT_EQ(messages[0], "READY=1\nSTATUS=active");
  EXPECT_EQ(messages[1], "STOPPING=1");
  EXPECT_EQ(r.output.find("systemd_notify_failed"), std::string::npos) << r.output;
}

void expect_clean_exit_on(int sig) {
  const std::string path =
      write_file("ok_" + std::to_string(sig),
                 "dds: {domain_id: " + std::to_string(exo::test::unique_domain_id()) +
                     "}\nlog: {level: info}\n");
  Process p({PROBE_SERVICE, "--config", path}, path + ".stderr");
  // Give it time to come up, then stop it.
  std::this_thread::sleep_for(1500ms);
  ASSERT_TRUE(p.running());
  p.kill(sig);
  const auto code = p.wait(10s);
  ASSERT_TRUE(code.has_value()) << "did not stop within 10 s";
  EXPECT_EQ(*code, 0);
  std::ifstream err(path + ".stderr");
  const std::string log((std::istreambuf_iterator<char>(err)), std::istreambuf_iterator<char>());
  EXPECT_NE(log.find("event=active"), std::string::npos) << log;
  EXPECT_NE(log.find("event=stopped exit_code=0"), std::string::npos) << log;
  std::remove(path.c_str());
  std::remove((path + ".stderr").c_str());
}

TEST(ServiceSkeleton, ServiceCanFinishByItself) {
  const auto r = run_command({PROBE_SERVICE, "--exit-after-s", "0.5", "--log-level", "warn"}, 20s);
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(ServiceSkeleton, BadOptionValueExitsTwo) {
  const auto r = run_command({PROBE_SERVICE, "--exit-after-s", "soon"}, 20s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--exit-after-s: expected seconds"), std::string::npos) << r.output;
}

TEST(ServiceSkeleton, SigtermStopsCleanly) { expect_clean_exit_on(SIGTERM); }
TEST(ServiceSkeleton, SigintStopsCleanly) { expect_clean_exit_on(SIGINT); }

}  // namespace
