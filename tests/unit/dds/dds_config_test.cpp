// DDS settings: the YAML section, the QoS presets per topic class, and the XML profiles shipped
// in deploy/dds/ (they must load and give the transports they promise).

#include <gtest/gtest.h>

#include <functional>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastdds/dds/domain/DomainParticipant.hpp>

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include "dds/network_wait.hpp"
#include "dds/participant.hpp"
#include "dds/qos.hpp"
#include "process.hpp"

namespace exo::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

DdsConfig parse(const std::string& yaml) {
  auto doc = config::Document::from_string(yaml, "dds.yaml");
  DdsConfig c = DdsConfig::from_config(doc.root(), "svc");
  doc.finish();
  return c;
}

TEST(DdsConfig, DefaultsAreSharedMemoryWithServiceName) {
  const DdsConfig c = parse("");
  EXPECT_EQ(c.transport, Transport::kSharedMemory);
  EXPECT_EQ(c.participant_name, "svc");
  EXPECT_EQ(c.qos.realtime.deadline_ms, 3);
  EXPECT_EQ(c.qos.realtime.data_sharing, DataSharing::kOff);
}

TEST(DdsConfig, ProfileFileMakesTransportProfileByDefault) {
  EXPECT_EQ(parse("profile_file: x.xml\n").transport, Transport::kProfile);
  EXPECT_EQ(parse("profile_file: x.xml\ntransport: udp\n").transport, Transport::kUdp);
}

TEST(DdsConfig, RejectsBadValuesNamingTheKey) {
  const std::pair<const char*, const char*> cases[] = {
      {"domain_id: 300\n", "domain_id"},
      {"transport: can\n", "transport"},
      {"discovery_server: 127.0.0.1\n", "discovery_server"},
      {"discovery_server: 127.0.0.1:99999\n", "discovery_server"},
      {"udp_interfaces: [eth0]\n", "udp_interfaces[0]"},
      {"qos: {realtime: {deadline_ms: -1}}\n", "qos.realtime.deadline_ms"},
      {"qos: {realtime: {data_sharing: auto}}\n", "qos.realtime.data_sharing"},
      {"qos: {realtime: {dedline_ms: 3}}\n", "qos.realtime.dedline_ms"},
  };
  for (const auto& [yaml, key] : cases) {
    try {
      (void)parse(yaml);
      ADD_FAILURE() << "accepted " << yaml;
    } catch (const config::ConfigError& e) {
      EXPECT_EQ(e.key_path(), key) << e.what();
    }
  }
}

TEST(Qos, RealTimeClassIsBestEffortKeepLastWithDeadlineAndNoDataSharing) {
  QosConfig q;
  const fdds::DataWriterQos w = writer_qos(q, TopicClass::kRealTime);
  EXPECT_EQ(w.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
  EXPECT_EQ(w.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
  EXPECT_EQ(w.history().depth, 1);
  EXPECT_EQ(w.deadline().period.to_ns(), 3'000'000);
  EXPECT_EQ(w.liveliness().kind, fdds::AUTOMATIC_LIVELINESS_QOS);
  EXPECT_EQ(w.liveliness().lease_duration.to_ns(), 100'000'000);
  EXPECT_EQ(w.data_sharing().kind(), fdds::OFF);
  const fdds::DataReaderQos r = reader_qos(q, TopicClass::kRealTime);
  EXPECT_EQ(r.deadline().period.to_ns(), 3'000'000);
  EXPECT_EQ(r.history().depth, kRealTimeReaderDepth) << "a late listener must not lose samples";
  EXPECT_EQ(r.data_sharing().kind(), fdds::OFF);
}

TEST(Qos, StateClassIsReliableTransientLocalKeepLastOne) {
  QosConfig q;
  const fdds::DataReaderQos r = reader_qos(q, TopicClass::kState);
  EXPECT_EQ(r.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(r.durability().kind, fdds::TRANSIENT_LOCAL_DURABILITY_QOS);
  EXPECT_EQ(r.history().depth, 1);
}

TEST(Qos, RecordClassKeepsConfiguredDepthAndDataSharingOnWhenAsked) {
  QosConfig q;
  q.records.history_depth = 12;
  q.records.data_sharing = DataSharing::kOn;
  const fdds::DataWriterQos w = writer_qos(q, TopicClass::kRecord);
  EXPECT_EQ(w.reliability().kind, fdds::RELIABLE_RELIABILITY_QOS);
  EXPECT_EQ(w.history().depth, 12);
  EXPECT_EQ(w.data_sharing().kind(), fdds::AUTO);
}

DdsConfig profile_config(const std::string& file, const std::string& profile) {
  DdsConfig c;
  c.domain_id = test::unique_domain_id();
  c.participant_name = "profile_test";
  c.profile_file = std::string(EXO_DEPLOY_DIR) + "/dds/" + file;
  c.profile_name = profile;
  c.transport = Transport::kProfile;
  return c;
}

template <typename Descriptor>
bool has_transport(const Participant& p) {
  for (const auto& t : p.get()->get_qos().transport().user_transports) {
    if (dynamic_cast<const Descriptor*>(t.get()) != nullptr) return true;
  }
  return false;
}

using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;

TEST(DeployProfiles, RealTimeHostProfileIsSharedMemoryOnly) {
  Participant p(profile_config("rt_host.xml", "exo_rt_host"));
  EXPECT_FALSE(p.get()->get_qos().transport().use_builtin_transports);
  EXPECT_TRUE(has_transport<SharedMemTransportDescriptor>(p));
  EXPECT_FALSE(has_transport<UDPv4TransportDescriptor>(p));
}

TEST(DeployProfiles, LearnerProfilesHaveSharedMemoryAndUdp) {
  for (const char* name : {"exo_learner_remote", "exo_rt_bridge"}) {
    Participant p(profile_config("learner_link.xml", name));
    EXPECT_TRUE(has_transport<SharedMemTransportDescriptor>(p)) << name;
    EXPECT_TRUE(has_transport<UDPv4TransportDescriptor>(p)) << name;
  }
}

TEST(DeployProfiles, UnknownProfileNameFailsClearly) {
  try {
    Participant p(profile_config("rt_host.xml", "no_such_profile"));
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no participant profile 'no_such_profile'"),
              std::string::npos);
  }
}

TEST(Transports, ConfiguredTransportsAreTheOnlyOnes) {
  DdsConfig c;
  c.domain_id = test::unique_domain_id();
  c.transport = Transport::kUdp;
  Participant udp(c);
  EXPECT_FALSE(udp.get()->get_qos().transport().use_builtin_transports);
  EXPECT_TRUE(has_transport<UDPv4TransportDescriptor>(udp));
  EXPECT_FALSE(has_transport<SharedMemTransportDescriptor>(udp));
  c.transport = Transport::kBoth;
  Participant both(c);
  EXPECT_TRUE(has_transport<UDPv4TransportDescriptor>(both));
  EXPECT_TRUE(has_transport<SharedMemTransportDescriptor>(both));
}

TEST(NetworkWait, OnlyAParticipantForOtherHostsWithoutAWhitelistWaits) {
  DdsConfig c;
  c.transport = Transport::kUdp;
  EXPECT_FALSE(needs_network(c)) << "no peer: discovery by multicast, nothing to wait for";
  c.initial_peers = {"127.0.0.1"};
  EXPECT_FALSE(needs_network(c)) << "a peer on this host";
  c.initial_peers = {"10.1.2.3"};
  EXPECT_TRUE(needs_network(c));
  c.udp_interfaces = {"10.1.2.4"};
  EXPECT_FALSE(needs_network(c)) << "a whitelist: Fast DDS advertises the listed address";
  c.udp_interfaces.clear();
  c.transport = Transport::kSharedMemory;
  EXPECT_FALSE(needs_network(c));
  c.transport = Transport::kBoth;
  c.initial_peers.clear();
  c.discovery_server = "10.1.2.3:11811";
  EXPECT_TRUE(needs_network(c));
  c.discovery_server = "127.0.0.1:11811";
  EXPECT_FALSE(needs_network(c));
}

// In a namespace whose only non-loopback interface has no carrier (a veth whose peer is down),
// a participant for another host waits and then fails naming the setting; once the link runs it
// is created. Needs root (ip netns); skips otherwise.
TEST(NetworkWait, AParticipantForAnotherHostWaitsForARunningInterface) {
  if (geteuid() != 0) GTEST_SKIP() << "needs root (ip netns, veth)";
  const std::string ns = "exo_nw_" + std::to_string(getpid());
  const auto ip = [&](std::vector<std::string> args) {
    args.insert(args.begin(), "/usr/sbin/ip");
    return test::run_command(args, std::chrono::seconds(10)).exit_code == 0;
  };
  if (!ip({"netns", "add", ns})) GTEST_SKIP() << "ip netns refused";
  struct Cleanup {
    std::function<void()> f;
    ~Cleanup() { f(); }
  } cleanup{[&] { (void)ip({"netns", "del", ns}); }};
  ASSERT_TRUE(ip({"-n", ns, "link", "add", "nwa", "type", "veth", "peer", "name", "nwb"}));
  ASSERT_TRUE(ip({"-n", ns, "addr", "add", "10.78.0.1/24", "dev", "nwa"}));
  ASSERT_TRUE(ip({"-n", ns, "link", "set", "lo", "up"}));
  ASSERT_TRUE(ip({"-n", ns, "link", "set", "nwa", "up"}));  // nwb down: nwa has no carrier

  const int self = open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  const int target = open(("/var/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
  ASSERT_GE(self, 0);
  ASSERT_GE(target, 0);
  ASSERT_EQ(setns(target, CLONE_NEWNET), 0);
  close(target);
  struct Back {
    int fd;
    ~Back() {
      (void)setns(fd, CLONE_NEWNET);
      close(fd);
    }
  } back{self};

  EXPECT_FALSE(network_state().ready) << network_state().detail;
  DdsConfig c;
  c.domain_id = test::unique_domain_id();
  c.transport = Transport::kUdp;
  c.initial_peers = {"10.78.0.2"};
  c.network_wait_s = 0.3;
  try {
    Participant p(c);
    ADD_FAILURE() << "created without a running interface";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("dds.network_wait_s"), std::string::npos) << e.what();
  }

  ASSERT_TRUE(ip({"-n", ns, "link", "set", "nwb", "up"}));
  c.network_wait_s = 10.0;  // the carrier comes up within about a second (linkwatch)
  Participant p(c);
  EXPECT_TRUE(network_state().ready);
}

}  // namespace
}  // namespace exo::dds
