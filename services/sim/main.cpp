/// exo_sim: the simulated exoskeleton, pilot and cuffs, playing every CAN node (drives, cuff
/// force sensors, foot switches, inclinometers) on the buses of the frame map.

#include "service/runner.hpp"
#include "sim_service.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_sim";
  info.summary =
      "Simulated exoskeleton (both legs), pilot (walking a gait profile) and cuffs, in real time\n"
      "at >= 5 kHz, playing every CAN node of the frame map on the configured buses (a virtual\n"
      "bus by default), with a ground-truth CSV log and fault injection.";
  info.config_help =
      "  sim:\n"
      "    physics_file: FILE     model, pilot, cuffs, sensors, gait profile (default: the\n"
      "                           repository's deploy/config/sim_physics.yaml); relative paths\n"
      "                           are relative to the config file\n"
      "    profile: FILE          gait profile replacing the physics file's (deploy/profiles/)\n"
      "    frame_map: FILE        the same frame map exo_can_io uses (default: repository's)\n"
      "    buses: {<bus>: {backend: virtual, virtual: {name, loss_probability, delay_us, ...}}}\n"
      "    ground_truth_csv: FILE (\"\": off), ground_truth_rate_hz: 1000\n"
      "    drive_rpdo_timeout_ms: 10  a drive with torque on that gets no RPDO for this long\n"
      "            drops its torque, disables (switch-on disabled) and sends EMCY 8250h, as\n"
      "            a drive whose master died (0: not monitored)\n"
      "    cadence_changes: [{at_s, factor}]  the pilot's cadence times factor from the first\n"
      "            heel strike at or after at_s (simulator time); replaces the physics file's\n"
      "            gait.cadence_changes\n"
      "    faults: [{at_s, kind, ...}]  kinds: heartbeat_stop {node}, drive_fault {joint, code},\n"
      "            emcy {node, code}, sensor_dropout / sensor_restore {sensor, index},\n"
      "            cuffs_detached, cuffs_attached, missed_heel_strike {leg: right | left: the\n"
      "            heel switch stays open through that foot's next stance}; sensors: encoder,\n"
      "            torque, cuff_force, heel_switch, toe_switch, inclinometer;\n"
      "            bus faults (bus: a frame-map bus, actuators | sensors, or both):\n"
      "            frame_loss {bus, rate: 0..1, duration_s: 0 = to the end, direction: both |\n"
      "              send | receive}: each frame the nodes send (the TPDOs, heartbeats, EMCYs),\n"
      "              receive (the master's SYNC, RPDOs, NMT) or both (default) is dropped with\n"
      "              probability rate (seeded by the physics seed); a later frame_loss on the\n"
      "              bus replaces it, rate 0 ends it\n"
      "            corrupt_burst {bus, count, mode: dlc | payload}: the next count frames the\n"
      "              nodes send go out damaged: a wrong length (dlc, default: every decoder\n"
      "              rejects it) or random data bytes (payload: only the frame map's min/max\n"
      "              ranges reject them)\n"
      "  ServiceStatus counters of the bus faults: frames_dropped (both directions),\n"
      "  frames_dropped_in (of those, frames the nodes did not receive), frames_corrupted.\n";
  info.options = {
      {"profile", "FILE", "gait profile (overrides sim.profile)"},
      {"ground-truth", "FILE", "write the ground-truth CSV here (overrides sim.ground_truth_csv)"},
      {"fault", "SPEC",
       "faults to inject: \"kind,at_s=T,key=value;...\" (as sim.faults), e.g.\n"
       "\"frame_loss,at_s=3,bus=both,rate=0.01,duration_s=2\""},
  };
  exo::sim_service::SimService service;
  return exo::service::run_service(argc, argv, info, service);
}
