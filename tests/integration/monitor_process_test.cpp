// exo_monitor against the running loop (issue 9, "Monitoring"): list, echo, hz, status and
// latency as a person would run them, each checked against what the loop is known to do
// (which service writes and reads which topic, 1 kHz frames with consecutive seq, the five
// services' status, a chain latency of a few ms); and the command line's refusals.
//
// Built twice. With EXO_MONITOR_FROM_ANOTHER_HOST (test_monitor_netns_processes, suite
// MonitorFromAnotherHost) the loop runs in one network namespace with `transport: both` (the
// monitoring network's address, the monitor's host as initial peer) and every exo_monitor
// command from a second namespace over UDP only (acceptance 1 of issue 9); two checks more
// there: the loop's own samples stay on shared memory (no UDP on the real-time namespace's
// loopback), and a JointCommand from the other host never reaches exo_can_io. Needs root
// (ip netns, veth); skips otherwise.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "json_fields.hpp"
#include "loop_rig.hpp"
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
#include <thread>

#include "netns.hpp"
#define MONITOR_SUITE MonitorFromAnotherHost
#else
#define MONITOR_SUITE MonitorOfTheLoop
#endif

namespace exo {
namespace {

using test::json_number;
using test::lines_of;
using test::Process;
using test::Rig;
using test::run_command;
using namespace std::chrono_literals;

class MONITOR_SUITE : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    std::string dds_settings = "transport: shm";
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
    if (geteuid() != 0) {
      skip_ = "needs root (ip netns, veth)";
      return;
    }
    lock_ = new test::OneLoopAtATime();
    net_ = new test::Netns();
    if (!net_->ok()) {
      skip_ = "ip netns refused: " + net_->error();
      return;
    }
    // The loop's processes start from this thread: they are in the real-time namespace.
    enter_ = new test::EnterNetns(net_->rt);
    dds_settings = "transport: both, udp_interfaces: [\"" + net_->rt_addr +
                   "\"], initial_peers: [\"" + net_->ln_addr + "\"]";
#endif
    rig_ = new Rig("monitor", "", dds_settings);
    *processes_ = test::start_loop(*rig_, {EXO_SIM_BIN, EXO_CAN_IO_BIN, EXO_GAIT_PHASE_BIN,
                                           EXO_TRAJECTORY_BIN, EXO_IMPEDANCE_BIN});
    // The observer is shared memory only: it finds `both` services too.
    up_ = test::wait_loop_up(rig_->domain, 60s);
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
    std::ofstream(config()) << "dds: {transport: udp, domain_id: " << rig_->domain
                            << ", udp_interfaces: [\"" << net_->ln_addr << "\"], initial_peers: [\""
                            << net_->rt_addr << "\"]}\n";
#else
    std::ofstream(config()) << "dds: {transport: shm, domain_id: " << rig_->domain << "}\n";
#endif
  }
  static void TearDownTestSuite() {
    for (Process& p : *processes_) p.kill(SIGTERM);
    for (Process& p : *processes_) (void)p.wait(10s);
    processes_->clear();
    delete rig_;
    rig_ = nullptr;
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
    delete enter_;
    delete net_;
    delete lock_;
    enter_ = nullptr;
    net_ = nullptr;
    lock_ = nullptr;
#endif
  }
  void SetUp() override {
    if (!skip_.empty()) GTEST_SKIP() << skip_;
    ASSERT_TRUE(up_) << "the loop never came up";
  }

  static std::string config() { return rig_->dir + "/config/monitor.yaml"; }
  // exo_monitor with `args`, the test's config and warnings only; from the other namespace in
  // the MonitorFromAnotherHost build.
  static std::vector<std::string> monitor_argv(std::vector<std::string> args) {
    std::vector<std::string> argv = {Rig::binary(EXO_MONITOR_BIN)};
    argv.insert(argv.end(), args.begin(), args.end());
    argv.insert(argv.end(), {"--config", config(), "--log-level", "warn"});
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
    argv = net_->in(net_->ln, argv);
#endif
    return argv;
  }
  static test::RunResult monitor(std::vector<std::string> args, std::chrono::seconds timeout) {
    return run_command(monitor_argv(std::move(args)), timeout);
  }
  // How list shows where a service is reached: shared memory on its host, its UDP address
  // from the other.
  static std::string locator_pattern() {
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
    return "udp " + std::regex_replace(net_->rt_addr, std::regex("\\."), "\\.") + ":[0-9]+";
#else
    return "shm";
#endif
  }

  static Rig* rig_;
  static std::vector<Process>* processes_;
  static bool up_;
  static std::string skip_;
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
  static test::OneLoopAtATime* lock_;
  static test::Netns* net_;
  static test::EnterNetns* enter_;
#endif
};
Rig* MONITOR_SUITE::rig_ = nullptr;
std::vector<Process>* MONITOR_SUITE::processes_ = new std::vector<Process>();
bool MONITOR_SUITE::up_ = false;
std::string MONITOR_SUITE::skip_;
#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
test::OneLoopAtATime* MONITOR_SUITE::lock_ = nullptr;
test::Netns* MONITOR_SUITE::net_ = nullptr;
test::EnterNetns* MONITOR_SUITE::enter_ = nullptr;
#endif

TEST_F(MONITOR_SUITE, ListNamesTheServicesAndWhoWritesAndReadsEachTopic) {
  const test::RunResult r = monitor({"list", "--duration", "3"}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());
  for (const char* name :
       {"exo_sim", "exo_can_io", "exo_gait_phase", "exo_trajectory", "exo_impedance"}) {
    EXPECT_TRUE(std::regex_search(
        r.output, std::regex(std::string("\n  ") + name + "  [0-9a-f.]+  " + locator_pattern())))
        << name << " not among the participants";
  }
  // The chain, by topic: writer first, then readers.
  auto topic_block = [&](const std::string& topic) {
    const std::size_t at = r.output.find("\n  " + topic + "  [");
    if (at == std::string::npos) return std::string();
    const std::size_t end = r.output.find("\n  exo/", at + 3);
    return r.output.substr(at, end == std::string::npos ? std::string::npos : end - at);
  };
  const std::string frames = topic_block("exo/SensorFrame");
  EXPECT_NE(frames.find("[exo::SensorFrame]  1 writer(s)"), std::string::npos) << frames;
  EXPECT_NE(frames.find("writer  exo_can_io"), std::string::npos) << frames;
  for (const char* reader : {"exo_gait_phase", "exo_impedance"})
    EXPECT_NE(frames.find(std::string("reader  ") + reader), std::string::npos) << frames;
  const std::string commands = topic_block("exo/JointCommand");
  EXPECT_NE(commands.find("writer  exo_impedance"), std::string::npos) << commands;
  EXPECT_NE(commands.find("reader  exo_can_io"), std::string::npos) << commands;
  EXPECT_EQ(commands.find("writer  exo_can_io"), std::string::npos) << commands;
  const std::string desired = topic_block("exo/DesiredTrajectory");
  EXPECT_NE(desired.find("writer  exo_trajectory"), std::string::npos) << desired;
  EXPECT_EQ(r.output.find("exo_monitor"), std::string::npos) << "the monitor listed itself";
  EXPECT_EQ(r.output.find("_fastdds_statistics"), std::string::npos)
      << "statistics writers without the statistics profile";

  const test::RunResult j = monitor({"list", "--duration", "3", "--json"}, 30s);
  ASSERT_EQ(j.exit_code, 0) << j.output;
  EXPECT_NE(j.output.find("{\"topic\":\"exo/SensorFrame\",\"type\":\"exo::SensorFrame\",\"kind\":"
                          "\"writer\",\"participant\":\"exo_can_io\""),
            std::string::npos)
      << j.output;
}

TEST_F(MONITOR_SUITE, EchoPrintsSamplesWithConsecutiveSeqAndStopsAtTheCount) {
  const test::RunResult r = monitor({"echo", "SensorFrame", "--json", "--count", "20"}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> lines = lines_of(r.output);
  ASSERT_EQ(lines.size(), 20u) << r.output;
  double previous = NAN;
  int consecutive = 0;
  for (const std::string& l : lines) {
    ASSERT_EQ(l.rfind("{\"seq\":", 0), 0u) << l;
    EXPECT_TRUE(
        std::regex_search(l, std::regex(R"("q_rad":\[[-0-9.e]+,[-0-9.e]+,[-0-9.e]+,[-0-9.e]+\])")))
        << l;
    const double seq = json_number(l, "seq");
    if (!std::isnan(previous)) {
      EXPECT_GT(seq, previous) << "seq went backwards";
      consecutive += seq == previous + 1 ? 1 : 0;
    }
    previous = seq;
  }
  // The monitor is an ordinary reader on a loaded machine: most, not all, in a row.
  EXPECT_GE(consecutive, 15) << r.output;

  const test::RunResult t = monitor({"echo", "exo/JointCommand", "--count", "3"}, 30s);
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_TRUE(std::regex_search(t.output, std::regex(R"(torque_nm: \[[-0-9.e]+, )"))) << t.output;
  EXPECT_NE(t.output.find("mode: \""), std::string::npos) << t.output;
  std::size_t separators = 0;
  for (std::size_t at = t.output.find("---\n"); at != std::string::npos;
       at = t.output.find("---\n", at + 1))
    ++separators;
  EXPECT_EQ(separators, 3u) << t.output;
}

TEST_F(MONITOR_SUITE, EchoStopsCleanlyOnSigint) {
  Process p(monitor_argv({"echo", "GaitPhase"}), rig_->dir + "/monitor_echo.log");
  ASSERT_TRUE(p.wait_for_line("phase_rad: [", 20s).has_value()) << "no GaitPhase echoed";
  p.kill(SIGINT);
  EXPECT_EQ(p.wait(10s), 0) << test::read_file(rig_->dir + "/monitor_echo.log");
}

TEST_F(MONITOR_SUITE, HzMeasuresTheOneKilohertzFrames) {
  const test::RunResult r = monitor({"hz", "SensorFrame", "--duration", "4", "--json"}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> lines = lines_of(r.output);
  ASSERT_GE(lines.size(), 3u) << r.output;
  const std::string& last = lines.back();
  std::printf("%s\n", last.c_str());
  const double rate = json_number(last, "rate_hz");
  EXPECT_GT(rate, 900.0) << last;
  EXPECT_LT(rate, 1100.0) << last;
  EXPECT_NEAR(json_number(last, "period_mean_ms"), 1.0, 0.1) << last;
  EXPECT_GE(json_number(last, "period_max_ms"), json_number(last, "period_min_ms")) << last;
  EXPECT_EQ(json_number(last, "window"), 1000) << last;
  EXPECT_LT(json_number(last, "silent_s"), 0.5) << last;

  const test::RunResult text = monitor({"hz", "JointCommand", "--duration", "2"}, 30s);
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_TRUE(std::regex_search(text.output,
                                std::regex(R"(exo/JointCommand: average rate [0-9.]+ Hz  min )")))
      << text.output;
}

TEST_F(MONITOR_SUITE, StatusTabulatesEveryServiceWithItsLoopRate) {
  const test::RunResult r = monitor({"status", "--duration", "3.5", "--json"}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> lines = lines_of(r.output);
  ASSERT_GE(lines.size(), 3u) << r.output;
  const std::string& last = lines.back();
  for (const char* name :
       {"exo_sim", "exo_can_io", "exo_gait_phase", "exo_trajectory", "exo_impedance"}) {
    EXPECT_NE(last.find(std::string("\"service\":\"") + name + "\""), std::string::npos)
        << name << " missing from " << last;
  }
  // exo_can_io's loop runs at 1 kHz: its rate from two status samples a second apart.
  const std::size_t at = last.find("\"service\":\"exo_can_io\"");
  ASSERT_NE(at, std::string::npos);
  const std::size_t row = last.rfind("{\"age_s\":", at);
  const double rate = json_number(last, "rate_hz", row);
  std::printf("exo_can_io loop rate from its status: %.1f Hz\n", rate);
  // Its loop skips the cycles of a stall (this VM: ~920 of 1000 in a bad second, 739 in a
  // very bad one), so the rate is checked against the loop's own mean period in the same
  // status (its cycle timing, not the monitor's count): within 15 %, and in [100, 1100] Hz.
  const double period_us = json_number(last, "period_mean_us", row);
  std::printf("exo_can_io mean period from its status: %.1f us (%.1f Hz)\n", period_us,
              1e6 / period_us);
  EXPECT_GT(rate, 100.0) << last.substr(row, 300);
  EXPECT_LT(rate, 1100.0) << last.substr(row, 300);
  EXPECT_NEAR(rate, 1e6 / period_us, 0.15 * rate) << last.substr(row, 300);

  const test::RunResult table = monitor({"status", "--duration", "3.5"}, 30s);
  ASSERT_EQ(table.exit_code, 0) << table.output;
  EXPECT_NE(table.output.find("SERVICE          STATE        RATE_HZ"), std::string::npos)
      << table.output;
  // The last table: every service has had two samples by then (3.5 s at the 1 s status
  // period; 2.5 s was too short for a CI run whose exo_can_io status came late: its rate was
  // still "-"). exo_can_io's watchdog trips now and then on this VM, so its state may be
  // "safe" at that moment.
  const std::string last_table = table.output.substr(table.output.rfind("SERVICE "));
  EXPECT_TRUE(std::regex_search(last_table, std::regex("\nexo_can_io +[a-z]+ +[0-9]+\\.[0-9] ")))
      << table.output;
}

TEST_F(MONITOR_SUITE, LatencyOfTheChainFromTheSyncStamps) {
  const test::RunResult r = monitor({"latency", "--duration", "3.5", "--json"}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::vector<std::string> lines = lines_of(r.output);
  ASSERT_GE(lines.size(), 3u) << r.output;
  const std::string& last = lines.back();
  std::printf("%s\n", last.c_str());
  EXPECT_EQ(json_number(last, "foreign_stamps"), 0) << "one host, one clock: " << last;
  double previous_p50 = 0;
  for (const char* topic :
       {"exo/SensorFrame", "exo/GaitPhase", "exo/DesiredTrajectory", "exo/JointCommand"}) {
    const std::size_t at = last.find(std::string("\"topic\":\"") + topic + "\"");
    ASSERT_NE(at, std::string::npos) << topic;
    EXPECT_GT(json_number(last, "samples", at), 500) << topic << ": " << last;
    const double p50 = json_number(last, "p50_us", at);
    EXPECT_GT(p50, 0.0) << topic;
    EXPECT_LT(p50, 20'000.0) << topic << ": the chain takes a few ms, not tens";
    if (std::string(topic) == "exo/JointCommand") {
      // The command comes after the frame it is computed from.
      EXPECT_GT(p50, previous_p50 * 0.5) << last;
    }
    if (std::string(topic) == "exo/SensorFrame") previous_p50 = p50;
  }
}

#ifdef EXO_MONITOR_FROM_ANOTHER_HOST
// With `transport: both` the loop's samples between its own services go over shared memory
// only. Fast DDS 2.9 by itself sent each of them over UDP as well (7142 packets/s on the
// real-time host's loopback, one per sample per same-host reader: docs/monitoring.md); the
// participant now announces shared memory as its only user-traffic locator. Nothing of ours
// reads a real-time topic from the other namespace meanwhile, so the loopback carries
// discovery at most.
TEST_F(MONITOR_SUITE, TheLoopsOwnSamplesStayOnSharedMemory) {
  const std::uint64_t before = net_->packets(net_->rt, "lo", "tx_packets");
  test::Observer obs(rig_->domain);
  test::Seen seen;
  test::run_for(obs, seen, 3s);
  const std::uint64_t after = net_->packets(net_->rt, "lo", "tx_packets");
  std::printf("real-time namespace loopback: %llu packets in 3 s, %zu JointCommands seen\n",
              static_cast<unsigned long long>(after - before), seen.commands.size());
  EXPECT_GT(seen.commands.size(), 1500u) << "the loop is not running";
  // The loop over UDP would be ~7 packets per millisecond: 21 000 in 3 s.
  EXPECT_LT(after - before, 300u) << net_->sockets_and_counters();
}

// Nobody on the monitoring network may command the drives: a participant there discovers
// exo_can_io's JointCommand reader (its writer matches it), but the reader's only user-traffic
// locator is shared memory, which no other host can use, so 2000 commands change nothing at
// exo_can_io. Their seq is 10^6 beyond the loop's: taken, they would move newest_command_seq
// there; refused as out of order, they would count in future_commands.
TEST_F(MONITOR_SUITE, AJointCommandFromAnotherHostNeverReachesExoCanIo) {
  test::Observer watch(rig_->domain);
  auto io_counters = [&] {
    test::Seen s;
    test::run_for(watch, s, 1500ms);
    std::vector<std::uint64_t> v;
    if (s.status.count("exo_can_io") == 0) return v;
    for (const char* c : {"newest_command_seq", "future_commands", "invalid_commands"})
      v.push_back(test::counter_of(s.status.at("exo_can_io"), c).value_or(~0ull));
    return v;
  };
  const std::vector<std::uint64_t> before = io_counters();
  ASSERT_EQ(before.size(), 3u) << "no status of exo_can_io";
  std::int32_t matched = 0;
  std::uint64_t written = 0;
  std::string error;
  std::thread stranger([&] {
    try {
      const test::EnterNetns there(net_->ln);
      dds::DdsConfig c;
      c.domain_id = rig_->domain;
      c.participant_name = "stranger";
      c.transport = dds::Transport::kUdp;
      c.udp_interfaces = {net_->ln_addr};
      c.initial_peers = {net_->rt_addr};
      dds::Participant participant(c);
      dds::Writer<exo::JointCommandPubSubType> commands(participant, dds::topics::kJointCommand,
                                                        dds::TopicClass::kRealTime);
      const std::int64_t until = rt::now_ns() + 10'000'000'000;
      while (commands.counters().readers_matched.load() == 0 && rt::now_ns() < until)
        std::this_thread::sleep_for(50ms);
      matched = commands.counters().readers_matched.load();
      exo::JointCommand cmd;
      cmd.mode(exo::MODE_IMPEDANCE);
      for (std::size_t j = 0; j < 4; ++j) cmd.torque_nm()[j] = 5.0;
      for (std::uint64_t i = 0; i < 2000; ++i) {
        cmd.seq(before[0] + 1'000'000 + i);
        cmd.source_stamp_ns(rt::now_ns());
        written += commands.write(cmd) ? 1 : 0;
        std::this_thread::sleep_for(1ms);
      }
    } catch (const std::exception& e) {
      error = e.what();
    }
  });
  stranger.join();
  ASSERT_TRUE(error.empty()) << error;
  const std::vector<std::uint64_t> after = io_counters();
  ASSERT_EQ(after.size(), 3u);
  std::printf(
      "stranger on the other namespace: matched %d reader(s), wrote %llu JointCommands; "
      "exo_can_io newest_command_seq %llu -> %llu, future %llu -> %llu, invalid %llu -> %llu\n",
      matched, static_cast<unsigned long long>(written), static_cast<unsigned long long>(before[0]),
      static_cast<unsigned long long>(after[0]), static_cast<unsigned long long>(before[1]),
      static_cast<unsigned long long>(after[1]), static_cast<unsigned long long>(before[2]),
      static_cast<unsigned long long>(after[2]));
  EXPECT_GE(matched, 1) << "the stranger never discovered exo_can_io's reader: the check below "
                           "would pass for the wrong reason";
  EXPECT_EQ(written, 2000u);
  EXPECT_LT(after[0], before[0] + 1'000'000) << "a JointCommand from another host was taken";
  EXPECT_EQ(after[1], before[1]) << "a JointCommand from another host reached exo_can_io";
  EXPECT_EQ(after[2], before[2]);
}
#else
// deploy/dds/statistics.xml turns Fast DDS's statistics writers on: list shows them, written by
// the service that has the profile (and, above, not without it).
TEST(MonitorStatistics, TheStatisticsProfileAddsFastDdsStatisticsWritersThatListShows) {
  Rig rig("monitor_stats", "",
          "profile_file: " + std::string(EXO_SOURCE_DIR) +
              "/deploy/dds/statistics.xml, profile_name: exo_statistics");
  Process sim = rig.start(EXO_SIM_BIN, "sim");
  const std::string cfg = rig.dir + "/config/monitor.yaml";
  std::ofstream(cfg) << "dds: {transport: shm, domain_id: " << rig.domain << "}\n";
  const test::RunResult r =
      run_command({Rig::binary(EXO_MONITOR_BIN), "list", "--duration", "4", "--config", cfg}, 30s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* topic :
       {"_fastdds_statistics_history2history_latency", "_fastdds_statistics_network_latency",
        "_fastdds_statistics_publication_throughput", "_fastdds_statistics_physical_data"}) {
    EXPECT_TRUE(std::regex_search(
        r.output,
        std::regex(
            std::string("\n  ") + topic +
            "  \\[[a-zA-Z0-9:_]+\\]  1 writer\\(s\\), 0 reader\\(s\\)\n      writer  exo_sim\n")))
        << topic << " not written by exo_sim:\n"
        << r.output << rig.log("sim");
  }
  sim.kill(SIGTERM);
  EXPECT_EQ(sim.wait(10s), 0) << rig.log("sim");
}

// Refusals need no running system.
TEST(MonitorCommandLine, BadCommandsTopicsAndNumbersExitWith2WithOneLineNamingThem) {
  const std::string bin = Rig::binary(EXO_MONITOR_BIN);
  struct Case {
    std::vector<std::string> args;
    std::string names;
  };
  for (const Case& c : std::vector<Case>{
           {{"frobnicate"}, "unknown command 'frobnicate'"},
           {{"echo"}, "echo needs a TOPIC"},
           {{"hz", "--json"}, "hz needs a TOPIC"},
           {{"echo", "Nope"}, "TOPIC: 'Nope' is not a topic of the system"},
           {{"hz", "exo/sensorframe"}, "TOPIC: 'exo/sensorframe'"},
           {{"echo", "SensorFrame", "--count", "-1"}, "--count: '-1'"},
           {{"echo", "SensorFrame", "--count", "2.5"}, "--count: '2.5'"},
           {{"list", "--duration", "soon"}, "--duration: 'soon'"},
           {{"hz", "SensorFrame", "--window", "1"}, "--window: '1'"},
           {{"status", "--bogus"}, "unknown argument '--bogus'"},
       }) {
    std::vector<std::string> argv = {bin};
    argv.insert(argv.end(), c.args.begin(), c.args.end());
    const test::RunResult r = run_command(argv, 20s);
    std::string joined;
    for (const std::string& a : c.args) joined += a + " ";
    EXPECT_EQ(r.exit_code, 2) << joined << "\n" << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << joined << "\n" << r.output;
    EXPECT_EQ(lines_of(r.output).size(), 1u) << joined << "\n" << r.output;
  }
  const test::RunResult help = run_command({bin, "--help"}, 20s);
  EXPECT_EQ(help.exit_code, 0);
  for (const char* word : {"status ", "list ", "echo TOPIC", "hz TOPIC", "latency ", "--duration",
                           "--count", "--window"})
    EXPECT_NE(help.output.find(word), std::string::npos) << word << " not in --help";
}

#endif  // EXO_MONITOR_FROM_ANOTHER_HOST

}  // namespace
}  // namespace exo
