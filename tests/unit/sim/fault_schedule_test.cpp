// exo_sim's fault schedule (services/sim/fault_schedule.hpp): the missed_heel_strike kind from
// YAML and from the --fault text, and its errors.

#include "fault_schedule.hpp"

#include <gtest/gtest.h>

#include <string>

namespace exo::sim_service {
namespace {

TEST(FaultSchedule, MissedHeelStrikeNamesTheLeg) {
  auto doc = config::Document::from_string(
      "faults:\n"
      "  - {at_s: 9.5, kind: missed_heel_strike, leg: left}\n"
      "  - {at_s: 2.0, kind: missed_heel_strike, leg: right}\n",
      "sim.yaml");
  const std::vector<FaultEvent> f = faults_from_config(doc.root());
  doc.finish();
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].kind, FaultKind::kMissedHeelStrike);
  EXPECT_EQ(f[0].at_ns, 2'000'000'000);
  EXPECT_EQ(f[0].leg, Leg::kRight);
  EXPECT_EQ(f[1].leg, Leg::kLeft);
  EXPECT_STREQ(to_string(f[1].kind), "missed_heel_strike");
}

TEST(FaultSchedule, MissedHeelStrikeFromTheCommandLine) {
  const std::vector<FaultEvent> f =
      faults_from_text("missed_heel_strike,at_s=4,leg=left;cuffs_detached,at_s=1");
  ASSERT_EQ(f.size(), 2u);
  EXPECT_EQ(f[0].kind, FaultKind::kCuffsDetached);
  EXPECT_EQ(f[1].kind, FaultKind::kMissedHeelStrike);
  EXPECT_EQ(f[1].leg, Leg::kLeft);
  EXPECT_EQ(f[1].at_ns, 4'000'000'000);
}

TEST(FaultSchedule, MissedHeelStrikeWithoutOrWithABadLegNamesTheKey) {
  for (const char* text : {"missed_heel_strike,at_s=4", "missed_heel_strike,at_s=4,leg=middle"}) {
    try {
      (void)faults_from_text(text);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("leg"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace exo::sim_service
