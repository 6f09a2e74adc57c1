#include "sim/ground_truth_log.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sim_test_support.hpp"

namespace exo::sim {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  return out;
}

std::string temp_path(const char* name) { return ::testing::TempDir() + "/" + name; }

TEST(GroundTruthLog, HeaderHasTheDocumentedColumns) {
  const std::vector<std::string> cols = split(GroundTruthLog::header());
  ASSERT_EQ(cols.size(), 1u + 5u * 4u + 3u * 2u + 2u * 4u + 4u);
  EXPECT_EQ(cols[0], "time_s");
  EXPECT_EQ(cols[1], "exo_q_right_hip_rad");
  EXPECT_EQ(cols[5], "pilot_q_right_hip_rad");
  EXPECT_EQ(cols[9], "exo_qd_right_hip_rad_s");
  EXPECT_EQ(cols[13], "tau_applied_right_hip_nm");
  EXPECT_EQ(cols[17], "cuff_force_right_hip_n");
  EXPECT_EQ(cols[20], "cuff_force_left_knee_n");
  EXPECT_EQ(cols[21], "gait_phase_right_rad");
  EXPECT_EQ(cols[23], "heel_contact_right");
  EXPECT_EQ(cols[25], "toe_contact_right");
  EXPECT_EQ(cols[27], "pilot_qi_right_hip_rad");
  EXPECT_EQ(cols[31], "tau_command_right_hip_nm");
  EXPECT_EQ(cols[34], "tau_command_left_knee_nm");
  EXPECT_EQ(cols[35], "mono_ns");
  EXPECT_EQ(cols[36], "syncs");
  EXPECT_EQ(cols[37], "sync_counter");
  EXPECT_EQ(cols.back(), "last_torque_sync");
}

TEST(GroundTruthLog, WritesOneRowPerCallThatReadsBack) {
  const std::string path = temp_path("exo_ground_truth_test.csv");
  Simulator sim(testing::shipped_config("flat_walking"));
  {
    GroundTruthLog log = GroundTruthLog::open(path);
    for (int i = 0; i < 1000; ++i) {
      sim.step(testing::kDt5kHz);
      ASSERT_TRUE(log.write(sim.truth()));
    }
    EXPECT_EQ(log.rows(), 1000u);
    ASSERT_TRUE(log.flush());
  }
  std::ifstream in(path);
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, GroundTruthLog::header());
  const std::size_t columns = split(line).size();
  int rows = 0;
  std::string last;
  while (std::getline(in, line)) {
    ASSERT_EQ(split(line).size(), columns) << "row " << rows;
    last = line;
    ++rows;
  }
  EXPECT_EQ(rows, 1000);
  const std::vector<std::string> cells = split(last);
  EXPECT_NEAR(std::stod(cells[0]), sim.time_s(), 1e-9);
  EXPECT_NEAR(std::stod(cells[5]), sim.truth().pilot_q_rad(0), 1e-8);
  EXPECT_EQ(cells[23], sim.truth().heel_contact[0] ? "1" : "0");
  std::remove(path.c_str());
}

TEST(GroundTruthLog, OpenFailureNamesThePath) {
  try {
    (void)GroundTruthLog::open("/nonexistent-dir/x.csv");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent-dir/x.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace exo::sim
