#include "dds/dds_config.hpp"

#include <arpa/inet.h>

namespace exo::dds {

const char* to_string(Transport t) {
  switch (t) {
    case Transport::kSharedMemory:
      return "shm";
    case Transport::kUdp:
      return "udp";
    case Transport::kBoth:
      return "both";
    case Transport::kProfile:
      return "profile";
  }
  return "?";
}

namespace {
TopicClassQos class_from_config(const config::Node& n, TopicClassQos q) {
  q.deadline_ms = n.get_or_in<std::int64_t>("deadline_ms", q.deadline_ms, 0, 60'000);
  q.liveliness_lease_ms =
      n.get_or_in<std::int64_t>("liveliness_lease_ms", q.liveliness_lease_ms, 0, 600'000);
  q.history_depth = n.get_or_in<std::int32_t>("history_depth", q.history_depth, 1, 1024);
  q.data_sharing = n.get_enum_or("data_sharing", q.data_sharing,
                                 {{"off", DataSharing::kOff}, {"on", DataSharing::kOn}});
  return q;
}

bool valid_ipv4(const std::string& text) {
  in_addr addr{};
  return inet_pton(AF_INET, text.c_str(), &addr) == 1;
}
}  // namespace

DdsConfig DdsConfig::from_config(const config::Node& node, const std::string& default_name) {
  DdsConfig c;
  c.domain_id = node.get_or_in("domain_id", c.domain_id, 0, 232);
  c.participant_name = node.get_or<std::string>("participant_name", default_name);
  c.profile_file = node.get_or<std::string>("profile_file", "");
  c.profile_name = node.get_or<std::string>("profile_name", "");
  if (!c.profile_name.empty() && c.profile_file.empty()) {
    node.fail("profile_name", "needs profile_file");
  }
  c.transport = node.get_enum_or(
      "transport", c.profile_file.empty() ? Transport::kSharedMemory : Transport::kProfile,
      {{"shm", Transport::kSharedMemory},
       {"udp", Transport::kUdp},
       {"both", Transport::kBoth},
       {"profile", Transport::kProfile}});
  c.shm_segment_kib =
      node.get_or_in<std::uint32_t>("shm_segment_kib", c.shm_segment_kib, 64, 1u << 20);
  if (node.has("udp_interfaces")) {
    c.udp_interfaces = node.get_list<std::string>("udp_interfaces", 0, 64);
    for (std::size_t i = 0; i < c.udp_interfaces.size(); ++i) {
      if (!valid_ipv4(c.udp_interfaces[i])) {
        node.fail("udp_interfaces[" + std::to_string(i) + "]",
                  "'" + c.udp_interfaces[i] + "' is not an IPv4 address");
      }
    }
  }
  if (node.has("initial_peers")) {
    c.initial_peers = node.get_list<std::string>("initial_peers", 0, 64);
    for (std::size_t i = 0; i < c.initial_peers.size(); ++i) {
      if (!valid_ipv4(c.initial_peers[i])) {
        node.fail("initial_peers[" + std::to_string(i) + "]",
                  "'" + c.initial_peers[i] + "' is not an IPv4 address");
      }
    }
  }
  c.discovery_server = node.get_or<std::string>("discovery_server", "");
  if (!c.discovery_server.empty()) {
    const auto colon = c.discovery_server.rfind(':');
    bool ok = colon != std::string::npos && valid_ipv4(c.discovery_server.substr(0, colon));
    if (ok) {
      try {
        const int port = std::stoi(c.discovery_server.substr(colon + 1));
        ok = port > 0 && port < 65536;
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok) node.fail("discovery_server", "expected ipv4:port, got '" + c.discovery_server + "'");
  }
  c.participant_lease_s = node.get_or_in("participant_lease_s", c.participant_lease_s, 0.5, 3600.0);
  c.network_wait_s = node.get_or_in("network_wait_s", c.network_wait_s, 0.0, 600.0);
  if (auto q = node.child_if("qos")) {
    if (auto n = q->child_if("realtime")) c.qos.realtime = class_from_config(*n, c.qos.realtime);
    if (auto n = q->child_if("state")) c.qos.state = class_from_config(*n, c.qos.state);
    if (auto n = q->child_if("records")) c.qos.records = class_from_config(*n, c.qos.records);
    if (auto n = q->child_if("status")) c.qos.status = class_from_config(*n, c.qos.status);
  }
  return c;
}

}  // namespace exo::dds
