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
///   frame_loss bus=B rate=R [duration_s=D] [direction=both|send|receive]
///                                    frames on bus B (a frame-map bus name, or both) are
///                                    dropped with probability R for D s (0, the default: until
///                                    the end); direction: those the nodes send, those they
///                                    receive (the master's SYNC/RPDOs/NMT), or both (default).
///                                    A later frame_loss on the bus replaces it (rate=0 ends it)
///   corrupt_burst bus=B count=N [mode=dlc|payload]
///                                    the next N frames the nodes send on bus B go out damaged:
///                                    a wrong DLC (default, every decoder rejects it) or random
///                                    data bytes (only plausibility ranges reject them);
///                                    faulty_bus.hpp
/// Parsing is not real-time safe; the schedule is a sorted vector read by index.

#include <cstdint>
#include <string>
#include <vector>

#include "config/config.hpp"
#include "faulty_bus.hpp"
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
  kFrameLoss,
  kCorruptBurst,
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
  // frame_loss, corrupt_burst:
  std::uint32_t bus_mask = 0;    ///< bit b: frame-map bus b
  double rate = 0.0;             ///< probability of loss per frame, [0, 1]
  std::int64_t duration_ns = 0;  ///< 0: until the end
  LossDirection direction = LossDirection::kBoth;
  std::uint32_t count = 0;  ///< frames to corrupt
  Corruption corruption = Corruption::kDlc;
};

/// Bus names of the default frame map, for the `bus` key when no other map is given.
inline const std::vector<std::string> kDefaultBusNames = {"actuators", "sensors"};

/// Reads the `faults:` list; `bus_names` are the frame map's buses (index = bit of bus_mask).
/// Throws ConfigError naming the key.
std::vector<FaultEvent> faults_from_config(
    const config::Node& parent, const std::vector<std::string>& bus_names = kDefaultBusNames);
/// Parses the --fault text; errors are ConfigError with file "<command line>", key "--fault"
/// (or the key of the list item).
std::vector<FaultEvent> faults_from_text(
    const std::string& text, const std::vector<std::string>& bus_names = kDefaultBusNames);

}  // namespace exo::sim_service
