// DDS Security on the closed loop (issue 9): deploy/security/make_security.sh makes a CA, one
// identity per executable and signed governance and permissions; every service of the loop runs
// with its own credentials (a Fast DDS profile per service, docs/security.md). Checked:
//  - with security on the system runs (commands in impedance mode reach an authorised observer),
//    and the JointCommand latency with and without security is printed (the cost); a secured
//    exo_learner and exo_trajectory exchange CycleRecords and Policies (encrypted topics);
//  - a participant without credentials receives nothing, and its JointCommands never reach
//    exo_can_io (its newest command seq and its refused-command counters stay as they were);
//  - a participant with valid credentials but no permission for JointCommand cannot create a
//    JointCommand writer;
//  - an expired certificate and one signed by another CA are refused.
//  - the credentials also come from FASTRTPS_DEFAULT_PROFILES_FILE (the systemd units' way).
// Skips without openssl.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "loop_rig.hpp"
#include "process.hpp"
#include "rt/clock.hpp"

namespace exo {
namespace {

using test::Observer;
using test::Process;
using test::read_file;
using test::Rig;
using test::run_command;
using test::Seen;
using namespace std::chrono_literals;

constexpr const char* kLoop[] = {"sim", "can_io", "gait_phase", "trajectory", "impedance"};

std::string profile(const std::string& dir, const std::string& who) {
  return dir + "/profile_" + who + ".xml";
}

// A participant of the test's own, with `who`'s credentials ("" for none).
dds::DdsConfig config_for(int domain, const std::string& dir, const std::string& who) {
  dds::DdsConfig c;
  c.domain_id = domain;
  c.participant_name = "security_test_" + (who.empty() ? std::string("anonymous") : who);
  c.transport = dds::Transport::kSharedMemory;
  if (!who.empty()) {
    c.profile_file = profile(dir, who);
    c.profile_name = "exo_secure_" + who;
  }
  return c;
}

// The rig's config/<service>.yaml with exo_<service>'s credentials in its `dds:` section.
void with_credentials(Rig& rig, const std::string& dir, const std::string& service) {
  const std::string file = rig.dir + "/config/" + service + ".yaml";
  std::string text = read_file(file);
  const std::string who = "exo_" + service;
  const std::string from = "dds: {";
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << file;
  if (at == std::string::npos) return;
  text.insert(at + from.size(),
              "profile_file: " + profile(dir, who) + ", profile_name: exo_secure_" + who + ", ");
  std::ofstream(file) << text;
}

// The loop's services, each with its own credentials when `secure`.
std::vector<Process> start_loop(Rig& rig, const std::string& dir, bool secure,
                                std::size_t count = 5) {
  const char* bins[] = {EXO_SIM_BIN, EXO_CAN_IO_BIN, EXO_GAIT_PHASE_BIN, EXO_TRAJECTORY_BIN,
                        EXO_IMPEDANCE_BIN};
  std::vector<Process> loop;
  for (std::size_t i = 0; i < count; ++i) {
    if (secure) with_credentials(rig, dir, kLoop[i]);
    loop.push_back(rig.start(bins[i], kLoop[i]));
  }
  return loop;
}

// JointCommands in impedance mode seen within `timeout`, and their latency percentiles
// (arrival at the observer minus the SYNC stamp they carry) over the next `window`.
struct Latency {
  bool up = false;
  std::size_t samples = 0;
  double p50_us = 0, p99_us = 0;
};
Latency measure(Observer& obs, std::chrono::seconds timeout, std::chrono::seconds window) {
  Latency l;
  Seen s;
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (!l.up && std::chrono::steady_clock::now() < until) {
    test::run_for(obs, s, 200ms);
    l.up = std::count_if(s.commands.begin(), s.commands.end(),
                         [](const auto& c) { return c.second.mode == exo::MODE_IMPEDANCE; }) > 500;
  }
  if (!l.up) return l;
  s.commands.clear();
  test::run_for(obs, s, window);
  std::vector<double> us;
  for (const auto& [seq, c] : s.commands)
    us.push_back(static_cast<double>(c.received_ns - c.stamp) * 1e-3);
  std::sort(us.begin(), us.end());
  l.samples = us.size();
  if (!us.empty()) {
    l.p50_us = us[us.size() / 2];
    l.p99_us = us[std::min(us.size() - 1, us.size() * 99 / 100)];
  }
  return l;
}

bool openssl_found() {
  return run_command({"/usr/bin/env", "openssl", "version"}, 10s).exit_code == 0;
}

// deploy/security/make_security.sh into one directory, with an expired and a foreign identity,
// once per test process: Fast DDS keeps a profile it has loaded under its name, so a second
// set of files with the same profile names could not be loaded by this process. Removed at
// exit unless a test failed. EXO_SECURITY_REALTIME_PROTECTION=SIGN: the real-time topics
// signed, for the cost of it (docs/security.md); NONE, make_security.sh's default, otherwise.
struct Credentials {
  std::string dir = "/tmp/exo_security_test_" + std::to_string(getpid()) + "_pki";
  test::RunResult made;
  bool keep = false;
  Credentials() {
    const char* protection = std::getenv("EXO_SECURITY_REALTIME_PROTECTION");
    made =
        run_command({"/bin/bash", std::string(EXO_SOURCE_DIR) + "/deploy/security/make_security.sh",
                     "--out", dir, "--expired", "exo_expired", "--foreign", "exo_stranger",
                     "--realtime-protection", protection != nullptr ? protection : "NONE"},
                    120s);
  }
  ~Credentials() {
    if (!keep) (void)run_command({"/bin/rm", "-rf", dir}, 10s);
  }
};
Credentials& credentials() {
  static Credentials c;
  return c;
}

// exo_sim and exo_can_io with their credentials; the rest from strangers and the refused.
TEST(Security, StrangersNeitherReadNorCommandAndBadCertificatesAreRefused) {
  if (!openssl_found()) GTEST_SKIP() << "no openssl to make the credentials with";
  const std::string dir = credentials().dir;
  ASSERT_EQ(credentials().made.exit_code, 0) << credentials().made.output;
  Rig rig("security_io");
  std::vector<Process> loop = start_loop(rig, dir, true, 2);
  {
    // Up: an observer with exo_monitor's credentials sees exo_can_io's status.
    Observer obs(rig.domain, profile(dir, "exo_monitor"), "exo_secure_exo_monitor");
    Seen s;
    const auto until = std::chrono::steady_clock::now() + 60s;
    while (s.status.count("exo_can_io") == 0 && std::chrono::steady_clock::now() < until)
      test::run_for(obs, s, 200ms);
    ASSERT_EQ(s.status.count("exo_can_io"), 1u) << "no status of the secured exo_can_io:\n"
                                                << rig.log("can_io");
  }

  // The systemd units' way: the credentials from FASTRTPS_DEFAULT_PROFILES_FILE (their
  // environment file), the YAML naming no profile. exo_monitor sees the secured services.
  {
    const std::string cfg = rig.dir + "/config/monitor_env.yaml";
    std::ofstream(cfg) << "dds: {transport: shm, domain_id: " << rig.domain << "}\n";
    const test::RunResult r = run_command(
        {"/usr/bin/env", "FASTRTPS_DEFAULT_PROFILES_FILE=" + profile(dir, "exo_monitor"),
         EXO_MONITOR_BIN, "status", "--duration", "10", "--json", "--config", cfg, "--log-level",
         "warn"},
        60s);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find("\"service\":\"exo_can_io\""), std::string::npos)
        << "exo_monitor with the credentials of its environment file saw no exo_can_io:\n"
        << r.output;
  }

  // A participant without credentials: nothing arrives.
  {
    dds::Participant anonymous(config_for(rig.domain, dir, ""));
    dds::Wakeup wake;
    dds::Reader<exo::SensorFramePubSubType> frames(anonymous, dds::topics::kSensorFrame,
                                                   dds::TopicClass::kRealTime, &wake);
    dds::Reader<exo::ServiceStatusPubSubType> status(anonymous, dds::topics::kServiceStatus,
                                                     dds::TopicClass::kStatus, &wake);
    std::this_thread::sleep_for(3s);
    exo::SensorFrame f;
    exo::ServiceStatus st;
    std::size_t got = 0;
    while (frames.take(f)) ++got;
    while (status.take(st)) ++got;
    EXPECT_EQ(got, 0u) << "a participant without credentials received samples";
  }

  // Its JointCommands never reach exo_can_io (no exo_impedance here): the stranger commands
  // for 2 s, exo_can_io's newest command seq and refused counters do not move.
  Observer watch(rig.domain, profile(dir, "exo_monitor"), "exo_secure_exo_monitor");
  auto io_counters = [&] {
    Seen s;
    test::run_for(watch, s, 1500ms);
    std::vector<std::uint64_t> v;
    if (s.status.count("exo_can_io") == 0) return v;
    for (const char* c :
         {"newest_command_seq", "future_commands", "old_commands", "invalid_commands"})
      v.push_back(test::counter_of(s.status.at("exo_can_io"), c).value_or(~0ull));
    return v;
  };
  const std::vector<std::uint64_t> before = io_counters();
  ASSERT_EQ(before.size(), 4u) << "no status of exo_can_io";
  {
    dds::Participant anonymous(config_for(rig.domain, dir, ""));
    dds::Writer<exo::JointCommandPubSubType> commands(anonymous, dds::topics::kJointCommand,
                                                      dds::TopicClass::kRealTime);
    exo::JointCommand c;
    c.mode(exo::MODE_IMPEDANCE);
    for (std::size_t j = 0; j < 4; ++j) c.torque_nm()[j] = 5.0;
    for (std::uint64_t i = 0; i < 2000; ++i) {
      c.seq(before[0] + 1 + i);  // what exo_can_io would take if it got it
      c.source_stamp_ns(rt::now_ns());
      (void)commands.write(c);
      std::this_thread::sleep_for(1ms);
    }
  }
  const std::vector<std::uint64_t> after = io_counters();
  ASSERT_EQ(after.size(), 4u);
  std::printf(
      "exo_can_io newest_command_seq %llu -> %llu, future %llu -> %llu, old %llu -> "
      "%llu, invalid %llu -> %llu while a stranger sent 2000 JointCommands\n",
      static_cast<unsigned long long>(before[0]), static_cast<unsigned long long>(after[0]),
      static_cast<unsigned long long>(before[1]), static_cast<unsigned long long>(after[1]),
      static_cast<unsigned long long>(before[2]), static_cast<unsigned long long>(after[2]),
      static_cast<unsigned long long>(before[3]), static_cast<unsigned long long>(after[3]));
  EXPECT_EQ(after, before) << "a JointCommand without credentials reached exo_can_io";

  // Valid credentials (exo_monitor's), no permission to write JointCommand.
  {
    dds::Participant monitor(config_for(rig.domain, dir, "exo_monitor"));
    EXPECT_THROW(dds::Writer<exo::JointCommandPubSubType>(monitor, dds::topics::kJointCommand,
                                                          dds::TopicClass::kRealTime),
                 std::runtime_error)
        << "exo_monitor's credentials created a JointCommand writer";
    // Its reading is allowed (the control for the refusal above).
    EXPECT_NO_THROW(dds::Reader<exo::SensorFramePubSubType>(monitor, dds::topics::kSensorFrame,
                                                            dds::TopicClass::kRealTime, nullptr));
  }
  // An expired certificate, and one of another CA: no participant.
  for (const char* who : {"exo_expired", "exo_stranger"}) {
    EXPECT_THROW(dds::Participant(config_for(rig.domain, dir, who)), std::runtime_error)
        << who << "'s certificate was accepted";
  }

  for (auto it = loop.rbegin(); it != loop.rend(); ++it) it->kill(SIGTERM);
  for (Process& p : loop) EXPECT_EQ(p.wait(10s), 0);
  if (HasFailure()) credentials().keep = true;
}

// The five services with their credentials run the loop, and the cost of security on the
// real-time path is printed: the JointCommand latency (SYNC stamp to an observer) without and
// with it. In session 9 the secured loop came up in one of two runs; the real-time topics were
// then signed (metadata protection SIGN), and with that the loop's commands reached an
// observer 100-190 times later than without security (p50 135-142 ms) when it came up at all.
// They now have access control and no per-message protection (docs/security.md "The cost on
// the real-time path"); EXO_SECURITY_REALTIME_PROTECTION=SIGN measures the signed variant.
TEST(Security, TheWholeLoopRunsSecuredAndItsLatencyCostIsPrinted) {
  if (!openssl_found()) GTEST_SKIP() << "no openssl to make the credentials with";
  const std::string dir = credentials().dir;
  ASSERT_EQ(credentials().made.exit_code, 0) << credentials().made.output;

  // Without security first, for the cost: the same loop, the same observer.
  Latency plain;
  {
    Rig rig("security_plain");
    std::vector<Process> loop = start_loop(rig, dir, false);
    Observer obs(rig.domain);
    plain = measure(obs, 60s, 5s);
    for (auto it = loop.rbegin(); it != loop.rend(); ++it) it->kill(SIGTERM);
    for (Process& p : loop) EXPECT_EQ(p.wait(10s), 0);
  }
  ASSERT_TRUE(plain.up) << "the loop without security never came up";

  Rig rig("security");
  std::vector<Process> loop = start_loop(rig, dir, true);
  Latency secured;
  {
    // exo_monitor's credentials: it may read every topic.
    Observer obs(rig.domain, profile(dir, "exo_monitor"), "exo_secure_exo_monitor");
    secured = measure(obs, 90s, 5s);
  }
  ASSERT_TRUE(secured.up) << "the secured loop never came up; exo_impedance log:\n"
                          << rig.log("impedance") << "\nexo_can_io log:\n"
                          << rig.log("can_io");
  std::printf(
      "JointCommand latency (SYNC stamp to an observer), %zu / %zu samples in 5 s: without "
      "security p50 %.0f us p99 %.0f us; with security p50 %.0f us p99 %.0f us (x%.2f / "
      "x%.2f)\n",
      plain.samples, secured.samples, plain.p50_us, plain.p99_us, secured.p50_us, secured.p99_us,
      secured.p50_us / plain.p50_us, secured.p99_us / plain.p99_us);
  // Running, not just up: at 1 kHz, 5000 commands in the window; half of them is a loop that
  // keeps commanding (a stalled or overloaded one, as with SIGN, falls behind or stops).
  EXPECT_GE(secured.samples, 2500u) << "the secured loop stopped commanding";

  // The learner's link, encrypted (governance: Policy, IntentModel, CycleRecord): exo_learner
  // with its credentials decrypts exo_trajectory's CycleRecords, and exo_trajectory the
  // learner's Policies.
  with_credentials(rig, dir, "learner");
  Process learner = rig.start(EXO_LEARNER_BIN, "learner");
  {
    Observer obs(rig.domain, profile(dir, "exo_monitor"), "exo_secure_exo_monitor");
    Seen s;
    auto counter = [&](const char* service, const char* name) {
      const auto it = s.status.find(service);
      return it == s.status.end() ? 0 : test::counter_of(it->second, name).value_or(0);
    };
    const auto until = std::chrono::steady_clock::now() + 60s;
    while ((counter("exo_learner", "records") < 4 ||
            counter("exo_trajectory", "policies_received") < 1) &&
           std::chrono::steady_clock::now() < until) {
      test::run_for(obs, s, 500ms);
    }
    std::printf(
        "secured learner link: exo_learner took %llu CycleRecords, exo_trajectory %llu "
        "Policies\n",
        static_cast<unsigned long long>(counter("exo_learner", "records")),
        static_cast<unsigned long long>(counter("exo_trajectory", "policies_received")));
    EXPECT_GE(counter("exo_learner", "records"), 4u) << rig.log("learner");
    EXPECT_GE(counter("exo_trajectory", "policies_received"), 1u) << rig.log("trajectory");
  }
  learner.kill(SIGTERM);
  EXPECT_EQ(learner.wait(15s), 0) << rig.log("learner");

  for (auto it = loop.rbegin(); it != loop.rend(); ++it) it->kill(SIGTERM);
  for (Process& p : loop) EXPECT_EQ(p.wait(10s), 0);
  if (HasFailure()) credentials().keep = true;
}

}  // namespace
}  // namespace exo
