#pragma once
/// A DomainParticipant with one Publisher and one Subscriber, created from DdsConfig.
/// Not real-time safe: construction and destruction happen in configure()/shutdown().

#include <memory>
#include <string>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "dds/dds_config.hpp"

namespace exo::dds {

namespace fdds = eprosima::fastdds::dds;

class Participant {
 public:
  /// Creates the participant. Throws std::runtime_error with a clear message on failure
  /// (e.g. a profile file that does not load); the service turns it into exit code 1.
  /// `listener` (may be null; must outlive the participant) hears discovery from the first
  /// announcement on, which a listener set after creation could miss (exo_monitor list).
  explicit Participant(const DdsConfig& config,
                       fdds::DomainParticipantListener* listener = nullptr);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;
  Participant(Participant&&) = delete;
  Participant& operator=(Participant&&) = delete;

  /// Registers `type` (once per type name) and returns the topic `name` (created once).
  fdds::Topic* topic(const std::string& name, const fdds::TypeSupport& type);

  fdds::DomainParticipant* get() const { return participant_; }
  fdds::Publisher* publisher() const { return publisher_; }
  fdds::Subscriber* subscriber() const { return subscriber_; }
  const DdsConfig& config() const { return config_; }
  /// One line describing transports and discovery, for the start-up log.
  std::string describe() const;

 private:
  DdsConfig config_;
  fdds::DomainParticipant* participant_ = nullptr;
  fdds::Publisher* publisher_ = nullptr;
  fdds::Subscriber* subscriber_ = nullptr;
};

}  // namespace exo::dds
