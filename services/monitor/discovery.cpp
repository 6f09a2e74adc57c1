#include "discovery.hpp"

#include <fastdds/rtps/participant/ParticipantDiscoveryInfo.h>
#include <fastdds/rtps/reader/ReaderDiscoveryInfo.h>
#include <fastdds/rtps/writer/WriterDiscoveryInfo.h>
#include <fastrtps/utils/IPLocator.h>

#include <cstdio>
#include <set>
#include <sstream>

namespace exo::monitor {
namespace {

namespace rtps = eprosima::fastrtps::rtps;

template <typename T>
std::string str(const T& v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string locator_text(const rtps::Locator_t& l) {
  if (l.kind == LOCATOR_KIND_SHM) return "shm";
  if (l.kind == LOCATOR_KIND_UDPv4) {
    return "udp " + rtps::IPLocator::ip_to_string(l) + ":" + std::to_string(l.port);
  }
  return str(l);
}

std::string quoted(const std::string& v) {
  std::string o = "\"";
  for (const char c : v) {
    if (c == '"' || c == '\\') o += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) o += c;
  }
  return o + "\"";
}

std::string owner_name(const DiscoverySnapshot& s, const std::string& prefix) {
  const auto it = s.participants.find(prefix);
  return it == s.participants.end() ? "?" : it->second.name;
}

}  // namespace

void DiscoveryLog::on_participant_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                            rtps::ParticipantDiscoveryInfo&& info) {
  const std::string prefix = str(info.info.m_guid.guidPrefix);
  const std::lock_guard<std::mutex> lock(mutex_);
  DiscoveredParticipant& p = state_.participants[prefix];
  p.name = info.info.m_participantName.to_string();
  p.guid_prefix = prefix;
  p.alive = info.status == rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT ||
            info.status == rtps::ParticipantDiscoveryInfo::CHANGED_QOS_PARTICIPANT;
  // Where it is reached, for samples and for discovery: a `transport: both` service announces
  // shared memory only for samples, so from another host only its discovery address shows.
  std::set<std::string> locators;
  for (const rtps::Locator_t& l : info.info.default_locators.unicast) {
    locators.insert(locator_text(l));
  }
  for (const rtps::Locator_t& l : info.info.metatraffic_locators.unicast) {
    locators.insert(locator_text(l));
  }
  p.locators.assign(locators.begin(), locators.end());
  if (!p.alive) {
    // Its endpoints are gone with it (Fast DDS does not always withdraw them one by one).
    for (auto it = state_.endpoints.begin(); it != state_.endpoints.end();) {
      it = it->second.participant_prefix == prefix ? state_.endpoints.erase(it) : std::next(it);
    }
  }
}

void DiscoveryLog::on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                           rtps::ReaderDiscoveryInfo&& info) {
  note_endpoint(info.info, false, info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER);
}

void DiscoveryLog::on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                          rtps::WriterDiscoveryInfo&& info) {
  note_endpoint(info.info, true, info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER);
}

template <typename ProxyData>
void DiscoveryLog::note_endpoint(const ProxyData& data, bool writer, bool removed) {
  const std::string guid = str(data.guid());
  const std::lock_guard<std::mutex> lock(mutex_);
  if (removed) {
    state_.endpoints.erase(guid);
    return;
  }
  DiscoveredEndpoint& e = state_.endpoints[guid];
  e.topic = data.topicName().to_string();
  e.type = data.typeName().to_string();
  e.guid = guid;
  e.participant_prefix = str(data.guid().guidPrefix);
  e.writer = writer;
}

DiscoverySnapshot DiscoveryLog::snapshot() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  return state_;
}

std::string list_text(const DiscoverySnapshot& s, const std::string& own_prefix) {
  std::ostringstream o;
  std::size_t alive = 0;
  for (const auto& [prefix, p] : s.participants) alive += p.alive && prefix != own_prefix ? 1 : 0;
  o << "participants (" << alive << "):\n";
  for (const auto& [prefix, p] : s.participants) {
    if (!p.alive || prefix == own_prefix) continue;
    o << "  " << p.name << "  " << prefix;
    for (const std::string& l : p.locators) o << "  " << l;
    o << "\n";
  }
  // topic -> (type, writers, readers)
  struct Row {
    std::set<std::string> types;
    std::vector<std::string> writers, readers;
  };
  std::map<std::string, Row> topics;
  for (const auto& [guid, e] : s.endpoints) {
    if (e.participant_prefix == own_prefix) continue;
    Row& r = topics[e.topic];
    r.types.insert(e.type);
    (e.writer ? r.writers : r.readers).push_back(owner_name(s, e.participant_prefix));
  }
  o << "topics (" << topics.size() << "):\n";
  for (const auto& [topic, r] : topics) {
    o << "  " << topic << "  [";
    bool first = true;
    for (const std::string& t : r.types) {
      o << (first ? "" : " | ") << t;  // two types on one topic: a misconfigured writer
      first = false;
    }
    o << "]  " << r.writers.size() << " writer(s), " << r.readers.size() << " reader(s)\n";
    for (const std::string& w : r.writers) o << "      writer  " << w << "\n";
    for (const std::string& rd : r.readers) o << "      reader  " << rd << "\n";
  }
  return o.str();
}

std::string list_json(const DiscoverySnapshot& s, const std::string& own_prefix) {
  std::ostringstream o;
  o << "{\"participants\":[";
  bool first = true;
  for (const auto& [prefix, p] : s.participants) {
    if (!p.alive || prefix == own_prefix) continue;
    o << (first ? "" : ",") << "{\"name\":" << quoted(p.name)
      << ",\"guid_prefix\":" << quoted(prefix) << ",\"locators\":[";
    for (std::size_t i = 0; i < p.locators.size(); ++i)
      o << (i == 0 ? "" : ",") << quoted(p.locators[i]);
    o << "]}";
    first = false;
  }
  o << "],\"endpoints\":[";
  first = true;
  for (const auto& [guid, e] : s.endpoints) {
    if (e.participant_prefix == own_prefix) continue;
    o << (first ? "" : ",") << "{\"topic\":" << quoted(e.topic) << ",\"type\":" << quoted(e.type)
      << ",\"kind\":\"" << (e.writer ? "writer" : "reader")
      << "\",\"participant\":" << quoted(owner_name(s, e.participant_prefix))
      << ",\"guid\":" << quoted(guid) << "}";
    first = false;
  }
  o << "]}";
  return o.str();
}

}  // namespace exo::monitor
