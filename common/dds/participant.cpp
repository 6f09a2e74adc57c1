#include "dds/participant.hpp"

#include <unistd.h>

#include <fastdds/rtps/transport/TransportInterface.h>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>
#include <fastdds/dds/core/status/StatusMask.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <memory>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "dds/network_wait.hpp"

#include "exo_types/register_type_objects.h"

namespace exo::dds {

namespace {

using eprosima::fastdds::rtps::SharedMemTransportDescriptor;
using eprosima::fastdds::rtps::UDPv4TransportDescriptor;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

// GUID prefix of `fastdds discovery -i 0` (Fast DDS's default server id 0).
constexpr const char* kDefaultServerPrefix = "44.53.00.5f.45.50.52.4f.53.49.4d.41";

void apply_transports(const DdsConfig& c, fdds::DomainParticipantQos& qos) {
  if (c.transport == Transport::kProfile) return;
  auto& t = qos.transport();
  t.use_builtin_transports = false;
  t.user_transports.clear();
  if (c.transport == Transport::kSharedMemory || c.transport == Transport::kBoth) {
    auto shm = std::make_shared<SharedMemTransportDescriptor>();
    shm->segment_size(c.shm_segment_kib * 1024U);
    t.user_transports.push_back(shm);
  }
  if (c.transport == Transport::kUdp || c.transport == Transport::kBoth) {
    auto udp = std::make_shared<UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = c.udp_interfaces;
    // A whitelisted participant on the discovery server's own host reaches the server through
    // loopback (Fast DDS 2.9 sends to a local address over lo): without lo in the whitelist it
    // never discovers anything (measured in two namespaces, docs/architecture.md).
    if (!c.udp_interfaces.empty() && !c.discovery_server.empty() &&
        std::find(c.udp_interfaces.begin(), c.udp_interfaces.end(), "127.0.0.1") ==
            c.udp_interfaces.end()) {
      udp->interfaceWhiteList.emplace_back("127.0.0.1");
    }
    t.user_transports.push_back(udp);
  }
}

void apply_discovery(const DdsConfig& c, fdds::DomainParticipantQos& qos) {
  auto& builtin = qos.wire_protocol().builtin;
  if (c.transport != Transport::kProfile) {
    // With transport: profile the XML profile decides the lease too.
    builtin.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(c.participant_lease_s);
    builtin.discovery_config.leaseDuration_announcementperiod =
        eprosima::fastrtps::Duration_t(c.participant_lease_s / 3.0);
  }
  for (const std::string& peer : c.initial_peers) {
    Locator_t loc;
    IPLocator::setIPv4(loc, peer);
    builtin.initialPeersList.push_back(loc);
  }
  if (!c.discovery_server.empty()) {
    const auto colon = c.discovery_server.rfind(':');
    eprosima::fastdds::rtps::RemoteServerAttributes server;
    server.ReadguidPrefix(kDefaultServerPrefix);
    Locator_t loc;
    IPLocator::setIPv4(loc, c.discovery_server.substr(0, colon));
    loc.port = static_cast<uint32_t>(std::stoi(c.discovery_server.substr(colon + 1)));
    server.metatrafficUnicastLocatorList.push_back(loc);
    builtin.discovery_config.discoveryProtocol =
        eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    builtin.discovery_config.m_DiscoveryServers.push_back(server);
  }
}

// `transport: both`: user traffic between same-host endpoints over shared memory only.
// Fast DDS 2.9 announces every endpoint with all its participant's default locators, shared
// memory and UDP alike, and a writer then sends each sample over both (measured with
// scripts/monitor_netns_experiment.sh: three UDP sends per SensorFrame on exo_can_io's
// real-time thread, one per same-host reader, beside the shared-memory ones). With shared
// memory as the only user-traffic locator, same-host endpoints meet over it alone; a participant
// on another host cannot use that locator, still discovers this one over UDP (metatraffic
// unicast keeps both transports) and is written to at its own readers' UDP locators. This
// participant's readers are therefore unreachable from other hosts: a remote tool can watch the
// real-time topics, not write them (docs/architecture.md "Watching from another host").
// Discovery multicast is the shared-memory one, so that shared-memory-only participants of the
// host discover this one (Fast DDS leaves it out when UDP provides a multicast locator).
// Returns false when the participant id is not known (Fast DDS chooses it; nothing changed).
bool keep_user_traffic_local(const DdsConfig& c, fdds::DomainParticipantQos& qos) {
  const std::int32_t id = qos.wire_protocol().participant_id;
  if (c.transport != Transport::kBoth || id < 0) return false;
  for (const auto& descriptor : qos.transport().user_transports) {
    auto* shm = dynamic_cast<SharedMemTransportDescriptor*>(descriptor.get());
    if (shm == nullptr) continue;
    // The transport object is only asked for its locators (it carries this host's id, which
    // Fast DDS computes); it is never initialised, so it opens no shared memory.
    const std::unique_ptr<eprosima::fastdds::rtps::TransportInterface> transport(
        shm->create_transport());
    const auto& ports = qos.wire_protocol().port;
    const auto domain = static_cast<std::uint32_t>(c.domain_id);
    const std::uint32_t user_port = ports.portBase + ports.domainIDGain * domain + ports.offsetd3 +
                                    ports.participantIDGain * static_cast<std::uint32_t>(id);
    const std::uint32_t meta_port = ports.getUnicastPort(domain, static_cast<std::uint32_t>(id));
    eprosima::fastrtps::rtps::LocatorList_t user;
    eprosima::fastrtps::rtps::LocatorList_t meta;
    eprosima::fastrtps::rtps::LocatorList_t multicast;
    if (!transport->getDefaultUnicastLocators(user, user_port) || user.empty() ||
        !transport->getDefaultUnicastLocators(meta, meta_port) || meta.empty() ||
        !transport->getDefaultMetatrafficMulticastLocators(multicast,
                                                           ports.getMulticastPort(domain))) {
      return false;
    }
    // Metatraffic unicast over both: shared memory for this host, UDP (the any-address, which
    // Fast DDS expands to the whitelisted interfaces) for the others.
    Locator_t udp_meta;
    udp_meta.kind = LOCATOR_KIND_UDPv4;
    udp_meta.port = meta_port;
    IPLocator::setIPv4(udp_meta, 0, 0, 0, 0);
    meta.push_back(udp_meta);
    qos.wire_protocol().default_unicast_locator_list = user;
    qos.wire_protocol().builtin.metatrafficUnicastLocatorList = meta;
    qos.wire_protocol().builtin.metatrafficMulticastLocatorList = multicast;
    // Initial peers replace the multicast locators as the destinations of the participant's
    // announcements: without the shared-memory one among them, same-host participants would
    // only hear of each other through the UDP peers (measured: none did, unless the host's own
    // address was a peer, and then they met over UDP loopback).
    auto& peers = qos.wire_protocol().builtin.initialPeersList;
    if (!peers.empty()) {
      for (const auto& locator : multicast) peers.push_back(locator);
    }
    return true;
  }
  return false;
}

// Loads a Fast DDS XML profile file into the factory unless this process already did: Fast DDS
// 2.9 refuses a file whose profiles it holds ("Could not extract any profile"), so a second
// participant from the same file (a test with two secured observers) failed to start. Set-up
// only (a mutex, a set).
void load_profile_file_once(fdds::DomainParticipantFactory& factory, const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  const std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(file) != 0) return;
  if (factory.load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("cannot load Fast DDS XML profiles from " + file);
  }
  loaded.insert(file);
}

// Blocks until the interfaces a participant for other hosts needs are running (see
// network_wait.hpp for why); throws when they are not after config.network_wait_s.
void wait_for_network(const DdsConfig& config) {
  if (!needs_network(config)) return;
  NetworkState state = network_state();
  if (state.ready) return;
  spdlog::warn("event=network_wait participant={} wait_s={} reason=\"{}\"", config.participant_name,
               config.network_wait_s, state.detail);
  const auto until =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(config.network_wait_s);
  while (!state.ready && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    state = network_state();
  }
  if (!state.ready) {
    throw std::runtime_error(
        "no network for DDS participant " + config.participant_name + " after " +
        std::to_string(config.network_wait_s) + " s (dds.network_wait_s): " + state.detail +
        "; Fast DDS would advertise only 127.0.0.1 and no other host could reach it");
  }
  spdlog::info("event=network_ready participant={} {}", config.participant_name, state.detail);
}

// Participant ids are chosen here, not by Fast DDS, for every participant of the process:
// the lowest id not taken in this process and, for a shared-memory participant, whose
// shared-memory ports (metatraffic and user unicast, 7400 + 250 d + 10/11 + 2 id) have no files
// in /dev/shm. Fast DDS 2.9 takes the lowest id of the process and, when that port was left by
// a killed process, cleans the zombie port up while the live participants still hold its
// segment: they write into a removed segment and a restarted service is never heard
// (eProsima/Fast-DDS#4728, #5053; measured in session 7: a restarted exo_trajectory or
// exo_learner got nothing, in and out). A fresh port avoids the dead one altogether. Two
// processes starting at once may pick the same id; the second then finds the port busy and
// Fast DDS moves it to the next one, as before. Set-up only (a mutex, file lookups).
std::int32_t choose_participant_id(int domain_id, bool shared_memory, bool udp) {
  static std::mutex mutex;
  static std::set<std::int32_t> taken;  // by this process's participants, alive or not
  const std::lock_guard<std::mutex> lock(mutex);
  std::error_code ec;
  const bool look = shared_memory && std::filesystem::is_directory("/dev/shm", ec);
  // A shared-memory-only participant starts its search at an offset from the pid, so that
  // services started at the same moment rarely pick the same id (measured: a clash left one
  // process's status unheard in a CI run); one with UDP starts at 0, where UDP initial peers
  // look (Fast DDS probes ids 0-3 per peer).
  const std::int32_t first = udp ? 0 : static_cast<std::int32_t>(getpid() % 120);
  for (std::int32_t k = 0; k < 120; ++k) {
    const std::int32_t id = (first + k) % 120;
    if (taken.count(id) != 0) continue;
    bool used = false;
    const int meta = 7400 + 250 * domain_id + 10 + 2 * id;
    for (int port : {meta, meta + 1}) {
      const std::string base = "/dev/shm/fastrtps_port" + std::to_string(port);
      used = used || (look && (std::filesystem::exists(base, ec) ||
                               std::filesystem::exists(base + "_el", ec)));
    }
    if (used) continue;
    taken.insert(id);
    return id;
  }
  return -1;  // every id taken: Fast DDS chooses
}

}  // namespace

Participant::Participant(const DdsConfig& config, fdds::DomainParticipantListener* listener)
    : config_(config) {
  wait_for_network(config);
  exo_register_type_objects();
  // Intra-process delivery runs the reader's side (whose history allocates per sample in Fast
  // DDS 2.9) on the writing thread. Services are one per process, so nothing is lost by turning
  // it off, and a writer's real-time thread never does a reader's work (docs/architecture.md).
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  // FASTRTPS_DEFAULT_PROFILES_FILE (the systemd units' environment file) is read by Fast DDS
  // only when asked: without load_profiles() first, the default QoS below would be Fast DDS's
  // built-in one and the file's default profile ignored (found in session 9). A profile_file
  // from the config is loaded on top of it.
  (void)factory->load_profiles();
  if (!config.profile_file.empty()) load_profile_file_once(*factory, config.profile_file);
  fdds::DomainParticipantQos qos = factory->get_default_participant_qos();
  if (!config.profile_name.empty() && factory->get_participant_qos_from_profile(
                                          config.profile_name, qos) != ReturnCode_t::RETCODE_OK) {
    throw std::runtime_error("no participant profile '" + config.profile_name + "' in " +
                             config.profile_file);
  }
  qos.name(config.participant_name);
  // Answer TypeLookup requests so generic tools can fetch the types (TypeObjects come from
  // fastddsgen -typeobject).
  qos.wire_protocol().builtin.typelookup_config.use_server = true;
  apply_transports(config, qos);
  apply_discovery(config, qos);
  if (qos.wire_protocol().participant_id < 0) {
    qos.wire_protocol().participant_id = choose_participant_id(
        config.domain_id,
        config.transport == Transport::kSharedMemory || config.transport == Transport::kBoth,
        config.transport != Transport::kSharedMemory);
  }
  if (config.transport == Transport::kBoth && !keep_user_traffic_local(config, qos)) {
    spdlog::warn(
        "event=dds_both_unrestricted participant={} reason=\"no participant id of ours: "
        "same-host samples may go over UDP as well\"",
        config.participant_name);
  }
  // Discovery callbacks do not depend on the mask; no status goes to this listener.
  participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(config.domain_id), qos,
                                             listener, fdds::StatusMask::none());
  if (participant_ == nullptr) throw std::runtime_error("cannot create the DDS participant");
  publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (publisher_ == nullptr || subscriber_ == nullptr) {
    throw std::runtime_error("cannot create the DDS publisher/subscriber");
  }
}

Participant::~Participant() {
  if (participant_ != nullptr) {
    participant_->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  }
}

fdds::Topic* Participant::topic(const std::string& name, const fdds::TypeSupport& type) {
  if (fdds::TopicDescription* existing = participant_->lookup_topicdescription(name)) {
    return static_cast<fdds::Topic*>(existing);
  }
  if (participant_->find_type(type.get_type_name()).empty()) {
    // Discovery data carries the type's identifiers only, not the whole TypeObject: a Fast DDS
    // 2.9 participant that does not know our types (fast-discovery-server, a generic tool)
    // crashes building a dynamic type from a TypeObject with nested sequences (SIGSEGV in
    // TypeObjectFactory, seen with fast-discovery-server; docs/architecture.md). Tools fetch
    // the TypeObjects through the TypeLookup service instead.
    type->auto_fill_type_object(false);
    type->auto_fill_type_information(true);
    if (type.register_type(participant_) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("cannot register DDS type " + type.get_type_name());
    }
  }
  fdds::Topic* t = participant_->create_topic(name, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  if (t == nullptr) throw std::runtime_error("cannot create DDS topic " + name);
  return t;
}

std::string Participant::describe() const {
  std::string s = "domain=" + std::to_string(config_.domain_id) +
                  " participant=" + config_.participant_name +
                  " transport=" + to_string(config_.transport);
  if (!config_.profile_file.empty()) s += " profile_file=" + config_.profile_file;
  if (!config_.discovery_server.empty()) s += " discovery_server=" + config_.discovery_server;
  for (const auto& p : config_.initial_peers) s += " peer=" + p;
  return s;
}

}  // namespace exo::dds
