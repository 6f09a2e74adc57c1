// exo_monitor list: the report made from what discovery announced.

#include "discovery.hpp"

#include <gtest/gtest.h>

#include <string>

namespace exo::monitor {
namespace {

DiscoverySnapshot two_services_and_the_monitor() {
  DiscoverySnapshot s;
  s.participants["01.0f"] = {"exo_can_io", "01.0f", {"shm"}, true};
  s.participants["02.0f"] = {"exo_impedance", "02.0f", {"shm", "udp 10.0.0.1:7412"}, true};
  s.participants["03.0f"] = {"exo_monitor", "03.0f", {"shm"}, true};
  s.participants["04.0f"] = {"exo_gone", "04.0f", {"shm"}, false};
  s.endpoints["01.0f|1"] = {"exo/SensorFrame", "exo::SensorFrame", "01.0f|1", "01.0f", true};
  s.endpoints["02.0f|1"] = {"exo/SensorFrame", "exo::SensorFrame", "02.0f|1", "02.0f", false};
  s.endpoints["02.0f|2"] = {"exo/JointCommand", "exo::JointCommand", "02.0f|2", "02.0f", true};
  s.endpoints["01.0f|2"] = {"exo/JointCommand", "exo::JointCommand", "01.0f|2", "01.0f", false};
  s.endpoints["03.0f|1"] = {"exo/ServiceStatus", "exo::ServiceStatus", "03.0f|1", "03.0f", false};
  return s;
}

TEST(ListReport, NamesEachParticipantAndEachTopicsWritersAndReadersButNotItself) {
  const std::string t = list_text(two_services_and_the_monitor(), "03.0f");
  EXPECT_NE(t.find("participants (2):\n  exo_can_io  01.0f  shm\n  exo_impedance  02.0f  shm  "
                   "udp 10.0.0.1:7412\n"),
            std::string::npos)
      << t;
  EXPECT_EQ(t.find("exo_monitor"), std::string::npos) << "the monitor listed itself:\n" << t;
  EXPECT_EQ(t.find("exo_gone"), std::string::npos) << "a removed participant was listed:\n" << t;
  EXPECT_EQ(t.find("ServiceStatus"), std::string::npos) << "the monitor's own reader:\n" << t;
  EXPECT_NE(t.find("topics (2):\n  exo/JointCommand  [exo::JointCommand]  1 writer(s), 1 "
                   "reader(s)\n      writer  exo_impedance\n      reader  exo_can_io\n"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("  exo/SensorFrame  [exo::SensorFrame]  1 writer(s), 1 reader(s)\n      "
                   "writer  exo_can_io\n      reader  exo_impedance\n"),
            std::string::npos)
      << t;
}

TEST(ListReport, TwoTypesOnOneTopicAreBothShown) {
  DiscoverySnapshot s = two_services_and_the_monitor();
  s.endpoints["02.0f|9"] = {"exo/SensorFrame", "other::Frame", "02.0f|9", "02.0f", true};
  EXPECT_NE(list_text(s, "03.0f").find("[exo::SensorFrame | other::Frame]  2 writer(s)"),
            std::string::npos)
      << list_text(s, "03.0f");
}

TEST(ListReport, JsonHasTheSameContent) {
  const std::string j = list_json(two_services_and_the_monitor(), "03.0f");
  EXPECT_EQ(j.rfind("{\"participants\":[{\"name\":\"exo_can_io\",\"guid_prefix\":\"01.0f\","
                    "\"locators\":[\"shm\"]},",
                    0),
            0u)
      << j;
  EXPECT_NE(j.find("{\"topic\":\"exo/JointCommand\",\"type\":\"exo::JointCommand\",\"kind\":"
                   "\"reader\",\"participant\":\"exo_can_io\",\"guid\":\"01.0f|2\"}"),
            std::string::npos)
      << j;
  EXPECT_EQ(j.find("exo_monitor"), std::string::npos) << j;
  EXPECT_EQ(j.find("exo_gone"), std::string::npos) << j;
  EXPECT_EQ(j.back(), '}');
}

TEST(ListReport, AnEndpointOfAnUnannouncedParticipantIsShownWithAQuestionMark) {
  DiscoverySnapshot s;
  s.endpoints["09|1"] = {"exo/Policy", "exo::Policy", "09|1", "09", true};
  EXPECT_NE(list_text(s, "").find("      writer  ?\n"), std::string::npos) << list_text(s, "");
}

}  // namespace
}  // namespace exo::monitor
