#pragma once
/// Waiting for the network before a UDP participant exists.
///
/// Fast DDS 2.9 lists the host's interfaces once, when a participant is created, and skips every
/// interface that is not IFF_RUNNING (carrier up). A participant created while its link is still
/// coming up (a veth pair within ~1 s of `ip link set up`: the kernel's linkwatch defers the
/// carrier; a host whose network is not online yet when systemd starts the service) finds only
/// loopback: it advertises 127.0.0.1 as its only locator, its GUID carries the loopback host id,
/// and no other host can ever reach it, while it still reaches them (measured in the two-namespace
/// test: the learner sent ~120 datagrams/s to the real-time host and never matched;
/// docs/architecture.md, "Learner on another host"). So a participant meant for other hosts waits
/// until its interfaces run.

#include <string>

#include "dds/dds_config.hpp"

namespace exo::dds {

/// What the interface scan found.
struct NetworkState {
  bool ready = false;
  std::string detail;  ///< what is running, or what is missing (for a log line)
};

/// True when the participant talks UDP to other hosts on whatever interfaces it finds: UDP (or
/// both), no `udp_interfaces` whitelist, and an initial peer or a discovery server that is not a
/// loopback address. (With a whitelist Fast DDS advertises the listed addresses as they are,
/// running or not: measured, the real-time side of the two-namespace test.)
bool needs_network(const DdsConfig& config);

/// Scans the interfaces (getifaddrs): ready when at least one non-loopback IPv4 interface is up
/// and running.
NetworkState network_state();

}  // namespace exo::dds
