#pragma once
/// The generated type of each of the system's topics, for code that handles any topic with a
/// template (exo_monitor's taps, exo_record, exo_replay): visit_type(topic, f) calls
/// f(std::type_identity<XPubSubType>{}) for the topic's fastddsgen type.

#include <string>
#include <type_traits>

#include "exo_types/cycle_recordPubSubTypes.h"
#include "exo_types/desired_trajectoryPubSubTypes.h"
#include "exo_types/gait_phasePubSubTypes.h"
#include "exo_types/intent_estimatePubSubTypes.h"
#include "exo_types/intent_modelPubSubTypes.h"
#include "exo_types/joint_commandPubSubTypes.h"
#include "exo_types/policyPubSubTypes.h"
#include "exo_types/sensor_framePubSubTypes.h"
#include "exo_types/service_statusPubSubTypes.h"
#include "topic_tap.hpp"

namespace exo::monitor {

/// False (and `f` not called) for a topic that is not one of known_topics().
template <typename F>
bool visit_type(const TopicInfo& topic, F&& f) {
  const std::string n = topic.name;
  if (n == dds::topics::kSensorFrame) {
    f(std::type_identity<exo::SensorFramePubSubType>{});
  } else if (n == dds::topics::kGaitPhase) {
    f(std::type_identity<exo::GaitPhasePubSubType>{});
  } else if (n == dds::topics::kIntentEstimate) {
    f(std::type_identity<exo::IntentEstimatePubSubType>{});
  } else if (n == dds::topics::kDesiredTrajectory) {
    f(std::type_identity<exo::DesiredTrajectoryPubSubType>{});
  } else if (n == dds::topics::kJointCommand) {
    f(std::type_identity<exo::JointCommandPubSubType>{});
  } else if (n == dds::topics::kPolicy) {
    f(std::type_identity<exo::PolicyPubSubType>{});
  } else if (n == dds::topics::kIntentModel) {
    f(std::type_identity<exo::IntentModelPubSubType>{});
  } else if (n == dds::topics::kCycleRecord) {
    f(std::type_identity<exo::CycleRecordPubSubType>{});
  } else if (n == dds::topics::kServiceStatus) {
    f(std::type_identity<exo::ServiceStatusPubSubType>{});
  } else {
    return false;
  }
  return true;
}

}  // namespace exo::monitor
