// exo_learner as a real process over DDS against fake_trajectory (which validates and switches
// policies as exo_trajectory does and returns a CycleRecord per leg cycle with a cost the
// learner can reduce): updates complete and the cost falls, mismatched ids are discarded and
// counted, an IntentModel is published, every policy passes the trajectory's validator; kill -9
// then restart resumes at the checkpointed update count, and --fresh starts over.

#include <signal.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dds/endpoints.hpp"
#include "exo_types/intent_modelPubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "fake_trajectory.hpp"
#include "learner_checkpoint.hpp"
#include "process.hpp"

namespace exo {
namespace {

using test::Process;
using test::read_file;
using namespace std::chrono_literals;

std::vector<std::string> lines_of(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) {
    if (!l.empty()) out.push_back(l);
  }
  return out;
}

// A number field of a flat JSON object (or of a logfmt line with key=).
std::optional<double> field(const std::string& line, const std::string& key) {
  std::smatch m;
  const std::regex json("\"" + key + "\":(-?[0-9.eE+-]+|null)");
  if (std::regex_search(line, m, json)) {
    if (m[1] == "null") return std::nullopt;
    return std::stod(m[1]);
  }
  const std::regex logfmt("(^| )" + key + "=(-?[0-9.eE+-]+)");
  if (std::regex_search(line, m, logfmt)) return std::stod(m[2]);
  return std::nullopt;
}

dds::DdsConfig observer_config(int domain) {
  dds::DdsConfig c;
  c.domain_id = domain;
  c.participant_name = "observer";
  return c;
}

struct Rig {
  int domain = test::unique_domain_id();
  std::string dir;
  std::string cfg;
  std::string checkpoint;
  std::string progress;

  explicit Rig(const std::string& name) {
    dir = "/tmp/exo_learner_test_" + std::to_string(getpid()) + "_" + name;
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    checkpoint = dir + "/state/checkpoint.txt";
    progress = dir + "/progress.jsonl";
    cfg = dir + "/learner.yaml";
    // A deep record history: the learner is not real-time and may lag behind while it trains.
    std::ofstream(cfg) << "dds: {domain_id: " << domain
                       << ", qos: {records: {history_depth: 512}}}\n"
                       << R"(status: {period_s: 0.2}
)" << learner::testing::kToyMotionYaml
                       << R"(learner:
  checkpoint_file: )" << checkpoint
                       << "\n  progress_file: " << progress << R"(
  learning:
    seed: 5
    cycles_per_sequence: 2
    exploration: {shape_rad: 0.1, gain_nm_per_rad: 8.0, goal_rad: 0.03}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 8}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 3}
)" << learner::testing::kToyCostYaml
                       << R"(  intent:
    min_points: 100
    window_points: 600
    train_every_cycles: 30
    training: {num_inducing: 15, max_iterations: 40}
)";
  }
  ~Rig() {
    std::system(("rm -rf " + dir).c_str());
    std::system("fastdds shm clean >/dev/null 2>&1");
  }

  Process learner(const std::string& log, bool fresh = false) const {
    std::vector<std::string> argv = {EXO_LEARNER_BIN, "--config", cfg};
    if (fresh) argv.push_back("--fresh");
    return Process(argv, dir + "/" + log);
  }
  Process trajectory(int mismatch_every) const {
    return Process({FAKE_TRAJECTORY_BIN, "--domain", std::to_string(domain), "--config", cfg,
                    "--period-ms", "20", "--mismatch-every", std::to_string(mismatch_every)},
                   dir + "/fake.log");
  }
  // Waits until the progress file has `n` update lines; returns them.
  std::vector<std::string> wait_updates(std::size_t n, std::chrono::seconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    std::vector<std::string> l;
    while (std::chrono::steady_clock::now() < end) {
      l = lines_of(progress);
      if (l.size() >= n) return l;
      std::this_thread::sleep_for(50ms);
    }
    return l;
  }
  bool wait_log(const std::string& log, const std::string& needle,
                std::chrono::seconds timeout) const {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < end) {
      if (read_file(dir + "/" + log).find(needle) != std::string::npos) return true;
      std::this_thread::sleep_for(50ms);
    }
    return false;
  }
};

std::string line_with(const std::string& text, const std::string& needle) {
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    if (l.find(needle) != std::string::npos) return l;
  }
  return "";
}

TEST(LearnerProcess, CompletesUpdatesTheCostFallsMismatchesAreDiscardedAndAModelIsPublished) {
  Rig rig("learn");
  // The test's own reader of IntentModel (transient local: it gets the last one anyway).
  dds::Participant participant(observer_config(rig.domain));
  dds::Reader<exo::IntentModelPubSubType> models(participant, dds::topics::kIntentModel,
                                                 dds::TopicClass::kState);
  dds::Reader<exo::ServiceStatusPubSubType> status(participant, dds::topics::kServiceStatus,
                                                   dds::TopicClass::kStatus);

  Process learner = rig.learner("learner.log");
  ASSERT_TRUE(rig.wait_log("learner.log", "event=active", 20s))
      << read_file(rig.dir + "/learner.log");
  Process traj = rig.trajectory(7);
  const std::vector<std::string> updates = rig.wait_updates(24, 40s);
  ASSERT_GE(updates.size(), 24u) << read_file(rig.dir + "/learner.log");
  traj.kill(SIGTERM);
  std::optional<std::string> summary = traj.wait_for_line("\"summary\"", 5s);
  for (const std::string& l : traj.lines()) {
    if (l.find("\"summary\"") != std::string::npos) summary = l;  // wait() may have read it
  }
  ASSERT_TRUE(traj.wait(5s).has_value());
  ASSERT_TRUE(summary.has_value());
  // Until the learner has taken every record the fake sent (it may lag while training).
  const double sent = field(*summary, "records").value_or(-1);
  double taken = 0;
  for (int i = 0; i < 100 && taken != sent; ++i) {
    exo::ServiceStatus st;
    while (status.take(st)) {
      if (std::string(st.service().c_str()) != "exo_learner") continue;
      for (const exo::NamedCounter& c : st.counters()) {
        if (std::string(c.name().c_str()) == "records") taken = static_cast<double>(c.value());
      }
    }
    std::this_thread::sleep_for(100ms);
  }
  EXPECT_EQ(taken, sent);
  learner.kill(SIGTERM);
  EXPECT_EQ(learner.wait(10s), 0);
  const std::string log = read_file(rig.dir + "/learner.log");

  // Updates numbered 1, 2, ... and the cost of the mean falls.
  for (std::size_t i = 0; i < updates.size(); ++i) {
    EXPECT_EQ(field(updates[i], "update"), static_cast<double>(i + 1)) << updates[i];
  }
  double first = 0.0;
  double last = 0.0;
  for (std::size_t i = 0; i < 4; ++i) {
    first += field(updates[i], "mean_cost").value_or(0.0);
    last += field(updates[updates.size() - 1 - i], "mean_cost").value_or(1e9);
  }
  EXPECT_LT(last, 0.6 * first) << "first 4 updates " << first / 4 << ", last 4 " << last / 4;
  EXPECT_NE(line_with(log, "event=update update=1 ").find("sigma="), std::string::npos);

  // Every injected mismatch was discarded as such; nothing the fake refused.
  ASSERT_TRUE(summary.has_value());
  const double injected = field(*summary, "injected_mismatch").value_or(-1);
  EXPECT_GT(injected, 5);
  EXPECT_EQ(field(*summary, "policies_invalid"), 0.0);
  const std::string end = line_with(log, "event=summary");
  ASSERT_FALSE(end.empty()) << log;
  EXPECT_EQ(field(end, "discarded_rollout_mismatch"), injected) << end;
  EXPECT_EQ(field(end, "policies_refused"), 0.0) << end;
  // Most leg cycles carry a rollout (the rest: a batch's last rollouts still running, the
  // cycles of the built-in policy before the first Policy arrived, and the rollouts whose
  // records were spoiled on purpose, which are withdrawn and run again).
  EXPECT_GT(field(end, "rollouts").value_or(0) + injected, field(end, "records").value_or(0) * 0.6)
      << end;

  // The SPGP was trained and published in the form exo_gait_phase reads.
  exo::IntentModel m;
  bool got = false;
  for (int i = 0; i < 40 && !got; ++i) {
    got = models.take_latest(m);
    if (!got) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(got) << line_with(log, "intent");
  EXPECT_GT(m.model_id(), 0u);
  EXPECT_EQ(m.input_dim(), 2u);
  EXPECT_EQ(m.num_inducing(), 15u);
  EXPECT_EQ(m.joints()[3].alpha().size(), 15u);
  EXPECT_EQ(m.joints()[3].l_q().size(), 15u * 15u);
}

TEST(LearnerProcess, Kill9ThenRestartResumesAtTheCheckpointedUpdateCountAndFreshStartsOver) {
  Rig rig("resume");
  Process traj = rig.trajectory(0);
  std::size_t before = 0;
  {
    Process learner = rig.learner("learner1.log");
    const std::vector<std::string> u = rig.wait_updates(6, 40s);
    ASSERT_GE(u.size(), 6u) << read_file(rig.dir + "/learner1.log");
    learner.kill(SIGKILL);  // mid-run: records keep arriving
    (void)learner.wait(5s);
    before = lines_of(rig.progress).size();
  }
  std::system("fastdds shm clean >/dev/null 2>&1");
  auto ckpt = learner::load_learner_checkpoint(rig.checkpoint);
  ASSERT_TRUE(ckpt.has_value()) << ckpt.error().message;
  std::uint64_t saved = 0;
  for (const auto& leg : ckpt->planner.legs) {
    if (leg) saved += leg->shape_gain.search.adaptation.updates;
  }
  // The checkpoint is written before the progress line, so it holds at least what was shown.
  EXPECT_GE(saved, before);
  EXPECT_LE(saved, before + 1);

  {
    Process learner = rig.learner("learner2.log");
    ASSERT_TRUE(rig.wait_log("learner2.log", "event=resumed", 20s))
        << read_file(rig.dir + "/learner2.log");
    const std::string resumed = line_with(read_file(rig.dir + "/learner2.log"), "event=resumed");
    EXPECT_EQ(field(resumed, "updates"), static_cast<double>(saved)) << resumed;
    const std::vector<std::string> u = rig.wait_updates(before + 2, 40s);
    ASSERT_GE(u.size(), before + 2);
    // The progress file was appended to; the next update continues the count.
    EXPECT_EQ(field(u[before], "update"), static_cast<double>(saved + 1)) << u[before];
    learner.kill(SIGTERM);
    EXPECT_EQ(learner.wait(10s), 0);
  }
  {
    Process learner = rig.learner("learner3.log", /*fresh=*/true);
    ASSERT_TRUE(rig.wait_log("learner3.log", "event=fresh_start reason=--fresh", 20s));
    const std::vector<std::string> u = rig.wait_updates(1, 40s);
    ASSERT_GE(u.size(), 1u);
    EXPECT_EQ(field(u[0], "update"), 1.0) << u[0];
    learner.kill(SIGTERM);
    EXPECT_EQ(learner.wait(10s), 0);
  }
  traj.kill(SIGTERM);
  (void)traj.wait(5s);
}

TEST(LearnerProcess, BadKeyExitsWithCode2AndOneLineNamingIt) {
  const std::string path = "/tmp/exo_learner_badkey_" + std::to_string(getpid()) + ".yaml";
  std::ofstream(path) << "learner:\n  learning:\n    bounds: {gain_nm_per_rad: [10, 90]}\n";
  const test::RunResult r = test::run_command({EXO_LEARNER_BIN, "--config", path}, 10s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("learner.learning.bounds.gain_nm_per_rad"), std::string::npos)
      << r.output;
  const test::RunResult h = test::run_command({EXO_LEARNER_BIN, "--help"}, 10s);
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.output.find("--fresh"), std::string::npos);
  std::remove(path.c_str());
}

// issue 9, "The learner can train offline from a recording": a session of the learner and the
// fake trajectory service recorded with exo_record, learned from with --train-from into the
// checkpoint, and the online learner resuming from it (and publishing an intent model from
// the recorded data before any new record arrives).
TEST(LearnerProcess, TrainsOfflineFromARecordingAndTheOnlineLearnerResumesFromIt) {
  Rig rig("offline");
  const std::string rec = rig.dir + "/session.exorec";
  const std::string rec_cfg = rig.dir + "/record.yaml";
  std::ofstream(rec_cfg) << "dds: {domain_id: " << rig.domain << "}\n";
  {
    Process learner = rig.learner("online.log");
    ASSERT_TRUE(rig.wait_log("online.log", "event=active", 20s))
        << read_file(rig.dir + "/online.log");
    Process traj = rig.trajectory(0);
    const test::RunResult r =
        test::run_command({EXO_RECORD_BIN, "--out", rec, "--topics", "CycleRecord,Policy",
                           "--duration", "6", "--config", rec_cfg},
                          30s);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    traj.kill(SIGTERM);
    (void)traj.wait(5s);
    learner.kill(SIGTERM);
    EXPECT_EQ(learner.wait(10s), 0);
  }
  std::remove(rig.checkpoint.c_str());

  const test::RunResult off = test::run_command(
      {EXO_LEARNER_BIN, "--config", rig.cfg, "--train-from", rec, "--fresh"}, 120s);
  ASSERT_EQ(off.exit_code, 0) << off.output;
  std::string summary;
  std::istringstream lines(off.output);
  for (std::string l; std::getline(lines, l);) {
    if (l.rfind("{\"recording\":", 0) == 0) summary = l;
  }
  ASSERT_FALSE(summary.empty()) << off.output;
  std::printf("%s\n", summary.c_str());
  EXPECT_GT(field(summary, "cycle_records").value_or(0), 100.0) << summary;
  EXPECT_GT(field(summary, "policies").value_or(0), 50.0) << summary;
  EXPECT_EQ(field(summary, "undecodable"), 0.0) << summary;
  EXPECT_NE(summary.find("\"updated\":true"), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"trained\":true"), std::string::npos) << summary;
  EXPECT_NE(off.output.find("event=offline_done"), std::string::npos) << off.output;
  ASSERT_TRUE(std::filesystem::exists(rig.checkpoint)) << off.output;

  // Online again, without a trajectory service: it resumes the offline state and publishes an
  // intent model from the recorded data at once.
  dds::Participant participant(observer_config(rig.domain));
  dds::Reader<exo::IntentModelPubSubType> models(participant, dds::topics::kIntentModel,
                                                 dds::TopicClass::kState);
  Process resumed = rig.learner("resumed.log");
  ASSERT_TRUE(rig.wait_log("resumed.log", "event=resumed", 20s))
      << read_file(rig.dir + "/resumed.log");
  const std::string log = line_with(read_file(rig.dir + "/resumed.log"), "event=resumed");
  EXPECT_GE(field(log, "intent_points").value_or(0), 100.0) << log;
  exo::IntentModel m;
  bool got = false;
  for (int i = 0; i < 300 && !got; ++i) {
    got = models.take_latest(m);
    if (!got) std::this_thread::sleep_for(50ms);
  }
  EXPECT_TRUE(got) << "no IntentModel from the offline window: "
                   << read_file(rig.dir + "/resumed.log");
  resumed.kill(SIGTERM);
  EXPECT_EQ(resumed.wait(10s), 0);
}

TEST(LearnerProcess, TrainFromRefusesAMissingRecordingAndAConfigWithoutACheckpointFile) {
  Rig rig("offline_bad");
  const std::string missing = rig.dir + "/nothing.exorec";
  const test::RunResult r =
      test::run_command({EXO_LEARNER_BIN, "--config", rig.cfg, "--train-from", missing}, 20s);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find(missing), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(rig.checkpoint)) << "a checkpoint written from nothing";

  const std::string no_ckpt = rig.dir + "/no_checkpoint.yaml";
  std::ofstream(no_ckpt) << "learner:\n  learning:\n    seed: 1\n";
  const test::RunResult c =
      test::run_command({EXO_LEARNER_BIN, "--config", no_ckpt, "--train-from", missing}, 20s);
  EXPECT_EQ(c.exit_code, 2) << c.output;
  EXPECT_NE(c.output.find("learner.checkpoint_file"), std::string::npos) << c.output;
  const test::RunResult h = test::run_command({EXO_LEARNER_BIN, "--help"}, 10s);
  EXPECT_NE(h.output.find("--train-from RECORDING"), std::string::npos) << h.output;
}

}  // namespace
}  // namespace exo
