// exo_monitor's text of the IDL types (echo, echo --json) and its topic table.

#include "sample_text.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "topic_tap.hpp"

namespace exo::monitor {
namespace {

TEST(SampleJson, ASensorFrameIsOneObjectWithItsFieldsInIdlOrder) {
  exo::SensorFrame f;
  f.seq(7);
  f.source_stamp_ns(-3);
  f.q_rad()[0] = 0.25;
  f.q_rad()[3] = -1.5;
  f.heel_contact()[1] = true;
  f.statusword()[2] = 0x27;
  const std::string j = to_json(f);
  EXPECT_EQ(j.front(), '{');
  EXPECT_EQ(j.back(), '}');
  EXPECT_EQ(j.find('\n'), std::string::npos) << "one line per sample";
  EXPECT_EQ(j.rfind("{\"seq\":7,\"source_stamp_ns\":-3,\"q_rad\":[0.25,0,0,-1.5],", 0), 0u) << j;
  EXPECT_NE(j.find("\"heel_contact\":[false,true]"), std::string::npos) << j;
  EXPECT_NE(j.find("\"statusword\":[0,0,39,0]"), std::string::npos) << j;
  EXPECT_NE(j.find("\"arrived_mask\":0}"), std::string::npos) << j;
}

TEST(SampleJson, NonFiniteNumbersBecomeNullAndTextIsEscaped) {
  exo::JointCommand c;
  c.torque_nm()[1] = NAN;
  c.torque_nm()[2] = INFINITY;
  c.mode(exo::MODE_HOLD);
  EXPECT_NE(to_json(c).find("\"torque_nm\":[0,null,null,0],\"mode\":\"hold\""), std::string::npos)
      << to_json(c);
  exo::ServiceStatus s;
  s.service("exo_x");
  s.message("a \"quoted\" \\ word\tand a tab");
  exo::NamedCounter n;
  n.name("safe_entries");
  n.value(3);
  s.counters().push_back(n);
  const std::string j = to_json(s);
  EXPECT_NE(j.find("\"message\":\"a \\\"quoted\\\" \\\\ word\\u0009and a tab\""), std::string::npos)
      << j;
  EXPECT_NE(j.find("\"counters\":{\"safe_entries\":3}"), std::string::npos) << j;
  EXPECT_NE(j.find("\"loop\":{\"cycles\":0,"), std::string::npos) << j;
}

TEST(SampleJson, NestedListsOfStructsAreArraysOfObjects) {
  exo::CycleRecord r;
  r.leg(1);
  r.points().resize(2);
  r.points()[1].phase_rad(3.0);
  const std::string j = to_json(r);
  EXPECT_NE(j.find("\"leg\":1,"), std::string::npos) << j;
  EXPECT_NE(j.find("\"points\":[{\"phase_rad\":0,"), std::string::npos) << j;
  EXPECT_NE(j.find("},{\"phase_rad\":3,"), std::string::npos) << j;
  EXPECT_EQ(j.substr(j.size() - 3), "}]}") << "the points close the record";
}

TEST(SampleText, LongArraysAreCutSayingHowManyValuesThereAre) {
  exo::IntentModel m;
  m.model_id(4);
  m.joints()[0].l_m().assign(10000, 0.5);
  const std::string t = to_text(m);
  EXPECT_NE(t.find("model_id: 4\n"), std::string::npos) << t;
  EXPECT_NE(t.find("joints:\n  - [0]\n    input_mean: []\n"), std::string::npos) << t;
  EXPECT_NE(t.find("l_m: [0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, "
                   "0.5, 0.5, ... (10000 values)]"),
            std::string::npos)
      << t.substr(0, 600);
  EXPECT_NE(t.find("  - [3]\n"), std::string::npos) << "the fourth joint";
}

TEST(SampleText, EnumsAreNamed) {
  exo::GaitPhase g;
  g.state(exo::GAIT_LOST);
  EXPECT_NE(to_text(g).find("state: \"lost\"\n"), std::string::npos) << to_text(g);
  exo::ServiceStatus s;
  s.state(exo::STATE_FAULT);
  EXPECT_NE(to_text(s).find("state: \"fault\"\n"), std::string::npos);
}

TEST(Topics, AreFoundByFullOrShortNameAndUnknownOnesAreNot) {
  ASSERT_NE(find_topic("exo/SensorFrame"), nullptr);
  EXPECT_EQ(find_topic("SensorFrame"), find_topic("exo/SensorFrame"));
  EXPECT_STREQ(find_topic("JointCommand")->type, "exo::JointCommand");
  EXPECT_TRUE(find_topic("JointCommand")->stamped);
  EXPECT_FALSE(find_topic("Policy")->stamped);
  EXPECT_EQ(find_topic("sensorframe"), nullptr) << "names are case-sensitive, as in DDS";
  EXPECT_EQ(find_topic("exo/Nope"), nullptr);
  EXPECT_EQ(find_topic(""), nullptr);
  EXPECT_EQ(known_topics().size(), 9u);
}

}  // namespace
}  // namespace exo::monitor
