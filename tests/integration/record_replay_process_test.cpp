// exo_record and exo_replay (issue 9, acceptance 3): a recording of the running loop, replayed
// into a second domain where a second recorder listens, gives back the recorded samples: the
// same count per topic and the same bytes, in the same order, at the recorded pace. And the
// command lines' refusals.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "json_fields.hpp"
#include "loop_rig.hpp"
#include "recording.hpp"

namespace exo {
namespace {

using test::json_number;
using test::Process;
using test::Rig;
using test::run_command;
using namespace std::chrono_literals;

// Every payload of a recording, per topic name, in file order; and the arrival span.
struct Contents {
  std::map<std::string, std::vector<std::vector<std::uint8_t>>> payloads;
  std::int64_t first_ns = -1, last_ns = -1;
  std::string damaged;
};

Contents read_recording(const std::string& path) {
  Contents c;
  record::RecordingReader r = record::RecordingReader::open(path);
  while (std::optional<record::Record> rec = r.next()) {
    c.payloads[r.topics()[rec->topic].name].push_back(std::move(rec->payload));
    if (c.first_ns < 0) c.first_ns = rec->received_ns;
    c.last_ns = rec->received_ns;
  }
  c.damaged = r.damaged();
  return c;
}

const char* const kReplayed =
    "SensorFrame,GaitPhase,IntentEstimate,DesiredTrajectory,JointCommand,Policy,CycleRecord";

TEST(RecordReplay, ARecordingOfTheLoopReplayedElsewhereGivesBackItsSamples) {
  Rig rig("record");
  std::vector<Process> loop = test::start_loop(
      rig,
      {EXO_SIM_BIN, EXO_CAN_IO_BIN, EXO_GAIT_PHASE_BIN, EXO_TRAJECTORY_BIN, EXO_IMPEDANCE_BIN});
  ASSERT_TRUE(test::wait_loop_up(rig.domain, 60s)) << "the loop never came up";
  const std::string a_cfg = rig.dir + "/config/record_a.yaml";
  std::ofstream(a_cfg) << "dds: {transport: shm, domain_id: " << rig.domain << "}\n";
  const std::string first = rig.dir + "/loop.exorec";
  const test::RunResult rec =
      run_command({Rig::binary(EXO_RECORD_BIN), "--out", first, "--duration", "3", "--config",
                   a_cfg, "--log-level", "warn"},
                  60s);
  ASSERT_EQ(rec.exit_code, 0) << rec.output;
  std::printf("exo_record: %s", rec.output.c_str());
  for (Process& p : loop) p.kill(SIGTERM);
  for (Process& p : loop) EXPECT_EQ(p.wait(10s), 0);

  const Contents recorded = read_recording(first);
  EXPECT_EQ(recorded.damaged, "");
  for (const char* topic : {"exo/SensorFrame", "exo/GaitPhase", "exo/DesiredTrajectory",
                            "exo/JointCommand", "exo/ServiceStatus"}) {
    const std::size_t n = recorded.payloads.count(topic) ? recorded.payloads.at(topic).size() : 0;
    EXPECT_EQ(static_cast<double>(n), json_number(rec.output, topic))
        << topic << ": the summary does not count what the file holds";
    EXPECT_GT(n, std::string(topic) == "exo/ServiceStatus" ? 10u : 2000u) << topic;
  }
  EXPECT_EQ(json_number(rec.output, "dropped"), 0) << rec.output;

  // The second host: a domain of its own with a recorder, and the replay into it.
  const int domain_b = test::unique_domain_id();
  const std::string b_cfg = rig.dir + "/config/record_b.yaml";
  std::ofstream(b_cfg) << "dds: {transport: shm, domain_id: " << domain_b << "}\n";
  const std::string second = rig.dir + "/replayed.exorec";
  Process recorder(
      {Rig::binary(EXO_RECORD_BIN), "--out", second, "--topics", kReplayed, "--config", b_cfg},
      rig.dir + "/record_b.log");
  // --delay 2: the recorder's readers are matched before the first sample.
  const test::RunResult replay =
      run_command({Rig::binary(EXO_REPLAY_BIN), "--in", first, "--topics", kReplayed, "--rate", "1",
                   "--delay", "2", "--config", b_cfg, "--log-level", "warn"},
                  120s);
  ASSERT_EQ(replay.exit_code, 0) << replay.output;
  std::printf("exo_replay: %s", replay.output.c_str());
  std::this_thread::sleep_for(1s);
  recorder.kill(SIGINT);
  ASSERT_EQ(recorder.wait(10s), 0) << test::read_file(rig.dir + "/record_b.log");

  const Contents replayed = read_recording(second);
  EXPECT_EQ(replayed.damaged, "");
  std::size_t total = 0;
  for (const auto& [topic, payloads] : recorded.payloads) {
    if (topic == "exo/ServiceStatus" || topic == "exo/IntentModel") continue;  // not replayed
    total += payloads.size();
    ASSERT_EQ(replayed.payloads.count(topic), 1u) << topic << " never arrived";
    const auto& got = replayed.payloads.at(topic);
    EXPECT_EQ(got.size(), payloads.size()) << topic << ": counts differ";
    std::size_t same = 0;
    for (std::size_t i = 0; i < std::min(got.size(), payloads.size()); ++i)
      same += got[i] == payloads[i] ? 1 : 0;
    EXPECT_EQ(same, payloads.size())
        << topic << ": contents differ in " << payloads.size() - same << " samples";
  }
  EXPECT_EQ(static_cast<double>(total), json_number(replay.output, "published")) << replay.output;
  EXPECT_EQ(json_number(replay.output, "failed"), 0) << replay.output;
  // The recorded pace: the replay took the recording's span (3 s), not a burst.
  const double span_s = static_cast<double>(recorded.last_ns - recorded.first_ns) / 1e9;
  const double took_s = json_number(replay.output, "took_s");
  EXPECT_GT(took_s, span_s - 0.2) << "faster than recorded";
  EXPECT_LT(took_s, span_s + 1.5) << "much slower than recorded";
  const double replayed_span_s = static_cast<double>(replayed.last_ns - replayed.first_ns) / 1e9;
  EXPECT_NEAR(replayed_span_s, span_s, 0.5) << "the samples did not arrive at the recorded pace";
}

TEST(RecordReplayCommandLine, BadArgumentsExitWith2WithOneLineNamingThem) {
  const std::string dir = ::testing::TempDir();
  const std::string text = dir + "/exo_not_a_recording.txt";
  std::ofstream(text) << "not a recording\n";
  struct Case {
    std::vector<std::string> argv;
    std::string names;
  };
  for (const Case& c : std::vector<Case>{
           {{EXO_RECORD_BIN}, "--out: the recording's file is required"},
           {{EXO_RECORD_BIN, "--out", "/nonexistent_dir/x.exorec"}, "--out: '/nonexistent_dir"},
           {{EXO_RECORD_BIN, "--out", dir + "/x.exorec", "--topics", "Nope"},
            "--topics: 'Nope' is not a topic"},
           {{EXO_RECORD_BIN, "--out", dir + "/x.exorec", "--duration", "-2"}, "--duration: '-2'"},
           {{EXO_REPLAY_BIN}, "--in: the recording to replay is required"},
           {{EXO_REPLAY_BIN, "--in", dir + "/missing.exorec"}, "cannot open recording"},
           {{EXO_REPLAY_BIN, "--in", text}, "is not an exo recording"},
       }) {
    std::vector<std::string> argv = c.argv;
    argv[0] = Rig::binary(argv[0]);
    const test::RunResult r = run_command(argv, 20s);
    EXPECT_EQ(r.exit_code, 2) << c.names << "\n" << r.output;
    EXPECT_NE(r.output.find(c.names), std::string::npos) << r.output;
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  }
}

}  // namespace
}  // namespace exo
