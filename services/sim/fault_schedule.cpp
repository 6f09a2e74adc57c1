#include "fault_schedule.hpp"

#include <algorithm>
#include <sstream>

namespace exo::sim_service {

const char* to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kHeartbeatStop:
      return "heartbeat_stop";
    case FaultKind::kDriveFault:
      return "drive_fault";
    case FaultKind::kEmcy:
      return "emcy";
    case FaultKind::kSensorDropout:
      return "sensor_dropout";
    case FaultKind::kSensorRestore:
      return "sensor_restore";
    case FaultKind::kCuffsDetached:
      return "cuffs_detached";
    case FaultKind::kCuffsAttached:
      return "cuffs_attached";
    case FaultKind::kMissedHeelStrike:
      return "missed_heel_strike";
    case FaultKind::kFrameLoss:
      return "frame_loss";
    case FaultKind::kCorruptBurst:
      return "corrupt_burst";
  }
  return "?";
}

namespace {

const std::initializer_list<config::EnumName<FaultKind>> kKinds = {
    {"heartbeat_stop", FaultKind::kHeartbeatStop},
    {"drive_fault", FaultKind::kDriveFault},
    {"emcy", FaultKind::kEmcy},
    {"sensor_dropout", FaultKind::kSensorDropout},
    {"sensor_restore", FaultKind::kSensorRestore},
    {"cuffs_detached", FaultKind::kCuffsDetached},
    {"cuffs_attached", FaultKind::kCuffsAttached},
    {"missed_heel_strike", FaultKind::kMissedHeelStrike},
    {"frame_loss", FaultKind::kFrameLoss},
    {"corrupt_burst", FaultKind::kCorruptBurst}};

const std::initializer_list<config::EnumName<sim::SensorKind>> kSensors = {
    {"encoder", sim::SensorKind::kEncoder},      {"torque", sim::SensorKind::kTorque},
    {"cuff_force", sim::SensorKind::kCuffForce}, {"heel_switch", sim::SensorKind::kHeelSwitch},
    {"toe_switch", sim::SensorKind::kToeSwitch}, {"inclinometer", sim::SensorKind::kInclinometer}};

const std::initializer_list<config::EnumName<std::size_t>> kJointNamesEnum = {
    {"right_hip", 0}, {"right_knee", 1}, {"left_hip", 2}, {"left_knee", 3}};

const std::initializer_list<config::EnumName<Leg>> kLegNamesEnum = {{"right", Leg::kRight},
                                                                    {"left", Leg::kLeft}};

const std::initializer_list<config::EnumName<LossDirection>> kDirections = {
    {"both", LossDirection::kBoth},
    {"send", LossDirection::kSend},
    {"receive", LossDirection::kReceive}};

const std::initializer_list<config::EnumName<Corruption>> kCorruptions = {
    {"dlc", Corruption::kDlc}, {"payload", Corruption::kPayload}};

// `bus`: a bus of the frame map, or `both` (every bus).
std::uint32_t bus_mask(const config::Node& n, const std::vector<std::string>& bus_names) {
  const std::string name = n.get<std::string>("bus");
  const std::uint32_t all =
      bus_names.size() >= 32 ? UINT32_MAX : (std::uint32_t{1} << bus_names.size()) - 1;
  if (name == "both") return all;
  std::string known;
  for (std::size_t b = 0; b < bus_names.size() && b < 32; ++b) {
    if (bus_names[b] == name) return std::uint32_t{1} << b;
    known += bus_names[b] + ", ";
  }
  n.fail("bus", "the frame map has no bus '" + name + "' (buses: " + known + "or both)");
}

FaultEvent one(const config::Node& n, const std::vector<std::string>& bus_names) {
  FaultEvent f;
  f.at_ns = static_cast<std::int64_t>(n.get_in("at_s", 0.0, 1e6) * 1e9);
  f.kind = n.get_enum("kind", kKinds);
  switch (f.kind) {
    case FaultKind::kHeartbeatStop:
      f.node = static_cast<std::uint8_t>(n.get_in("node", 1, 127));
      break;
    case FaultKind::kDriveFault:
      f.joint = n.get_enum("joint", kJointNamesEnum);
      f.code = static_cast<std::uint16_t>(n.get_or_in("code", 0x2310, 0, 0xFFFF));
      break;
    case FaultKind::kEmcy:
      f.node = static_cast<std::uint8_t>(n.get_in("node", 1, 127));
      f.code = static_cast<std::uint16_t>(n.get_or_in("code", 0x1000, 0, 0xFFFF));
      break;
    case FaultKind::kSensorDropout:
    case FaultKind::kSensorRestore:
      f.sensor = n.get_enum("sensor", kSensors);
      f.index = static_cast<std::size_t>(n.get_in("index", 0, 3));
      break;
    case FaultKind::kMissedHeelStrike:
      f.leg = n.get_enum("leg", kLegNamesEnum);
      break;
    case FaultKind::kFrameLoss:
      f.bus_mask = bus_mask(n, bus_names);
      f.rate = n.get_in("rate", 0.0, 1.0);
      f.duration_ns = static_cast<std::int64_t>(n.get_or_in("duration_s", 0.0, 0.0, 1e6) * 1e9);
      f.direction = n.get_enum_or("direction", LossDirection::kBoth, kDirections);
      break;
    case FaultKind::kCorruptBurst:
      f.bus_mask = bus_mask(n, bus_names);
      f.count = static_cast<std::uint32_t>(n.get_in<std::int64_t>("count", 1, 1'000'000));
      f.corruption = n.get_enum_or("mode", Corruption::kDlc, kCorruptions);
      break;
    case FaultKind::kCuffsDetached:
    case FaultKind::kCuffsAttached:
      break;
  }
  return f;
}

void sort(std::vector<FaultEvent>& v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const FaultEvent& a, const FaultEvent& b) { return a.at_ns < b.at_ns; });
}

}  // namespace

std::vector<FaultEvent> faults_from_config(const config::Node& parent,
                                           const std::vector<std::string>& bus_names) {
  std::vector<FaultEvent> out;
  if (!parent.has("faults")) return out;
  for (const config::Node& n : parent.children("faults", 0, 256)) out.push_back(one(n, bus_names));
  sort(out);
  return out;
}

std::vector<FaultEvent> faults_from_text(const std::string& text,
                                         const std::vector<std::string>& bus_names) {
  // "kind,key=value,...;kind,..." becomes a YAML list and goes through the same checks.
  std::string yaml = "faults:\n";
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ';')) {
    if (item.find_first_not_of(' ') == std::string::npos) continue;
    std::stringstream fields(item);
    std::string field;
    bool first = true;
    yaml += "  - {";
    while (std::getline(fields, field, ',')) {
      const auto b = field.find_first_not_of(' ');
      const auto e = field.find_last_not_of(' ');
      if (b == std::string::npos) continue;
      field = field.substr(b, e - b + 1);
      if (!first) yaml += ", ";
      if (first) {
        yaml += "kind: " + field;
      } else {
        const auto eq = field.find('=');
        if (eq == std::string::npos) {
          throw config::ConfigError("<command line>", "--fault",
                                    "expected key=value, got '" + field + "'");
        }
        yaml += field.substr(0, eq) + ": " + field.substr(eq + 1);
      }
      first = false;
    }
    yaml += "}\n";
  }
  config::Document doc = [&] {
    try {
      return config::Document::from_string(yaml, "<command line --fault>");
    } catch (const config::ConfigError&) {
      throw config::ConfigError("<command line>", "--fault", "cannot parse '" + text + "'");
    }
  }();
  std::vector<FaultEvent> out = faults_from_config(doc.root(), bus_names);
  doc.finish();
  return out;
}

}  // namespace exo::sim_service
