#include "dds/network_wait.hpp"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <algorithm>

namespace exo::dds {

namespace {

bool is_loopback_address(const std::string& address) { return address.rfind("127.", 0) == 0; }

std::string host_of(const std::string& server) { return server.substr(0, server.rfind(':')); }

}  // namespace

bool needs_network(const DdsConfig& config) {
  if (config.transport != Transport::kUdp && config.transport != Transport::kBoth) return false;
  const auto remote = [](const std::string& a) { return !is_loopback_address(a); };
  if (!config.udp_interfaces.empty()) return false;
  return std::any_of(config.initial_peers.begin(), config.initial_peers.end(), remote) ||
         (!config.discovery_server.empty() && remote(host_of(config.discovery_server)));
}

NetworkState network_state() {
  std::string running;  // "name=address,..." of running non-loopback IPv4 interfaces
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return {false, "getifaddrs failed"};
  for (const ifaddrs* i = list; i != nullptr; i = i->ifa_next) {
    if (i->ifa_addr == nullptr || i->ifa_addr->sa_family != AF_INET) continue;
    if ((i->ifa_flags & IFF_LOOPBACK) != 0) continue;
    if ((i->ifa_flags & IFF_UP) == 0 || (i->ifa_flags & IFF_RUNNING) == 0) continue;
    char text[INET_ADDRSTRLEN] = {};
    const auto* in = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    if (inet_ntop(AF_INET, &in->sin_addr, text, sizeof text) == nullptr) continue;
    running += (running.empty() ? "" : ",") + std::string(i->ifa_name) + "=" + text;
  }
  freeifaddrs(list);
  if (running.empty()) return {false, "no IPv4 interface besides loopback is up and running"};
  return {true, "running: " + running};
}

}  // namespace exo::dds
