// exo_experiment --distributed: a scenario file drives the real processes end to end (the five
// real-time services over shared-memory DDS, exo_learner learning online, exo_monitor
// recording), and the summary is made from the simulator's ground truth and the services'
// status: a short flat-walking run (one learning loop: an update of each leg). A scenario the
// distributed system cannot run is refused naming the key.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "process.hpp"

namespace {

using namespace std::chrono_literals;
using exo::test::read_file;
using exo::test::run_command;

std::size_t lines_with(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(DistributedExperiment, AScenarioFileRunsTheProcessesLearnsAndIsSummarised) {
  const std::string out = "/tmp/exo_distributed_experiment_test_" + std::to_string(getpid());
  std::filesystem::remove_all(out);
  const auto r = run_command(
      {EXO_EXPERIMENT_BIN, "--config", EXO_SOURCE_DIR "/deploy/experiments/flat_walking.yaml",
       "--distributed", "--updates", "1", "--window", "4", "--out", out, "--bin", EXO_BIN_DIR},
      240s);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string summary = read_file(out + "/summary.txt");
  std::printf("%s\n", summary.c_str());
  EXPECT_NE(summary.find("demo summary (complete)"), std::string::npos) << summary;
  EXPECT_NE(summary.find("learner updates: 2"), std::string::npos) << summary;
  // Both windows of ground truth were found, and every real-time service reported.
  EXPECT_NE(summary.find("interaction force, right leg: RMS"), std::string::npos) << summary;
  EXPECT_NE(summary.find("interaction force, left  leg: RMS"), std::string::npos) << summary;
  for (const char* s : {"exo_can_io      deadline", "exo_gait_phase  deadline",
                        "exo_trajectory  deadline", "exo_impedance   deadline"}) {
    EXPECT_NE(summary.find(s), std::string::npos) << s << "\n" << summary;
  }
  EXPECT_NE(summary.find("end-to-end latency"), std::string::npos) << summary;
  // The learner ran with the scenario's settings and learned across the processes.
  const std::string progress = read_file(out + "/progress.jsonl");
  EXPECT_EQ(lines_with(progress, "\"update\":"), 2u) << progress;
  EXPECT_EQ(lines_with(progress, "\"leg\":\"right\""), 1u) << progress;
  EXPECT_EQ(lines_with(progress, "\"leg\":\"left\""), 1u) << progress;
  const std::string learner = read_file(out + "/config/learner.yaml");
  EXPECT_NE(learner.find("algorithm: efficient_pi2_cmaes"), std::string::npos) << learner;
  EXPECT_TRUE(std::filesystem::exists(out + "/demo_cost.png"));
  if (std::getenv("EXO_KEEP_TEST_DIR") == nullptr) std::filesystem::remove_all(out);
}

TEST(DistributedExperiment, TheSeatedSwingIsRefusedNamingThePhaseSource) {
  const auto r = run_command(
      {EXO_EXPERIMENT_BIN, "--config", EXO_SOURCE_DIR "/deploy/experiments/knee_swing.yaml",
       "--distributed", "--out", "/tmp/exo_distributed_refused"},
      30s);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("experiment.phase_source"), std::string::npos) << r.output;
  std::filesystem::remove_all("/tmp/exo_distributed_refused");
}

}  // namespace
