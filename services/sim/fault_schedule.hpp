#pragma once
/// Faults exo_sim injects at given times, from its YAML (`sim.faults`) or the command line
/// (`--fault "kind,at_s=5,node=1;kind,..."`). Kinds:
///   heartbeat_stop  node=N           the node stops its heartbeat and goes silent
///   drive_fault     joint=J code=C   CiA 402 fault + EMCY with code C (default 0x2310)
///   emcy            node=N code=C    an EMCY without a fault (C = 0: error reset)
///   sensor_dropout  sensor=S index=I its TPDOs stop (S: encoder, torque, cuff_force,
///   sensor_restore  sensor=S index=I   heel_switch, toe_switch, inclinometer)
///   cuffs_detached / cuffs_attached   the straps come loose / are fastened again
///   missed_heel_strike leg=L         the heel switch of leg L (right, left) stays open through
///                                    that foot's next stance: one heel strike is not seen
/// Parsing is not real-time safe; the schedule is a sorted vector read by index.

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "sim/simulator.hpp"

namespace exo::sim_service {

enum class FaultKind : std::uint8_t {
  kHeartbeatStop,
  kDriveFault,
  kEmcy,
  kSensorDropout,
  kSensorRestore,
  kCuffsDetached,
  kCuffsAttached,
  kMissedHeelStrike,
};
const char* to_string(FaultKind k);

struct FaultEvent {
  std::int64_t at_ns = 0;  ///< after the simulator's start
  FaultKind kind = FaultKind::kHeartbeatStop;
  std::uint8_t node = 0;
  std::size_t joint = 0;
  sim::SensorKind sensor = sim::SensorKind::kCuffForce;
  std::size_t index = 0;
  Leg leg = Leg::kRight;
  std::uint16_t code = 0x2310;  // CiA 301: continuous over-current (device output side)
};

/// Reads the `faults:` list. Throws ConfigError naming the key.
std::vector<FaultEvent> faults_from_config(const config::Node& parent);
/// Parses the --fault text; errors are ConfigError with file "<command line>", key "--fault".
std::vector<FaultEvent> faults_from_text(const std::string& text);

}  // namespace exo::sim_service
