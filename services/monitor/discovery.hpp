#pragma once
/// What DDS discovery has told exo_monitor: the participants of the domain and the writers and
/// readers of every topic, as announced (and withdrawn) by their owners. Fast DDS calls the
/// listener on its discovery threads; snapshot() may be called from any thread. Not real-time.

#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

namespace exo::monitor {

struct DiscoveredParticipant {
  std::string name;
  std::string guid_prefix;
  std::vector<std::string> locators;  ///< "shm", "udp 10.77.1.1:7412" ... (unicast, user data)
  bool alive = true;                  ///< false once removed or dropped (lease expired)
};

struct DiscoveredEndpoint {
  std::string topic;
  std::string type;
  std::string guid;
  std::string participant_prefix;  ///< guid prefix of the participant that owns it
  bool writer = true;
};

struct DiscoverySnapshot {
  std::map<std::string, DiscoveredParticipant> participants;  ///< by guid prefix
  std::map<std::string, DiscoveredEndpoint> endpoints;        ///< by guid; removed ones erased
};

class DiscoveryLog final : public eprosima::fastdds::dds::DomainParticipantListener {
 public:
  void on_participant_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                                eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
  void on_subscriber_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                               eprosima::fastrtps::rtps::ReaderDiscoveryInfo&& info) override;
  void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant* participant,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;

  DiscoverySnapshot snapshot() const;

 private:
  template <typename ProxyData>  // WriterProxyData or ReaderProxyData
  void note_endpoint(const ProxyData& data, bool writer, bool removed);
  mutable std::mutex mutex_;
  DiscoverySnapshot state_;
};

/// The report of `exo_monitor list`: participants (but `own_prefix`, the monitor's own), then
/// every topic with its type and the writers and readers on it, each named by its participant.
std::string list_text(const DiscoverySnapshot& s, const std::string& own_prefix);
std::string list_json(const DiscoverySnapshot& s, const std::string& own_prefix);

}  // namespace exo::monitor
