/// exo_can_io: CANopen master of the exoskeleton's two CAN buses and the last safety authority
/// before the drives. See can_io_service.hpp and `exo_can_io --help`.

#include "can_io_service.hpp"
#include "service/runner.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_can_io";
  info.summary =
      "CANopen master of the actuator and sensor buses: SYNC at the frame map's rate, one\n"
      "SensorFrame per SYNC, JointCommand torques to the drives through the safety gate (torque\n"
      "clamp, joint soft limits, command watchdog, safe state).";
  info.config_help =
      "  can_io:\n"
      "    frame_map: FILE        CANopen frame map (default: the repository's\n"
      "                           deploy/config/frame_map.yaml); relative to the config file.\n"
      "                           Its bus load and cycle timing are checked at start: a map that\n"
      "                           does not fit is refused (exit 2), the figures are logged.\n"
      "    buses: {<bus>: {backend: virtual | socketcan, virtual: {name, ...},\n"
      "                    socketcan: {interface, ...}}}  default: virtual bus exo_<bus>\n"
      "    tpdo_window_us: 600    after SYNC, wait at most this long for the TPDOs\n"
      "    fault_reset_on_request: true   SIGUSR2 resets drive faults and re-arms the gate\n"
      "    master: {heartbeat_timeout_factor: 2.5, startup_grace_ms: 3000,\n"
      "             velocity_cutoff_hz: 40, sync_counter: false}\n"
      "    safety:\n"
      "      torque_limit_nm: [4]   clamp (default 40, at most the drive's rated torque)\n"
      "      q_min_rad, q_max_rad: [4]  soft limits: no torque drives further past them\n"
      "      safe_state: zero_torque | damping, damping_nm_s_per_rad: [4] (2.0)\n"
      "      command_timeout_cycles: 2  a JointCommand older than this -> safe state\n"
      "      rearm: after_good_commands | explicit (SIGUSR2) | explicit_at_start (SIGUSR2\n"
      "             for the first arming after a start, as the systemd units install it),\n"
      "      rearm_good_commands: 20\n"
      "  ServiceStatus state: init, configured (= pre-operational: drives being enabled),\n"
      "  active (= operational), safe, fault. A JointCommand whose seq is not newer than the one\n"
      "  in hand (old_commands) or names a frame not sent yet (future_commands) is refused, the\n"
      "  good one stays; a non-finite torque is the safe state (invalid_commands). A drive's\n"
      "  EMCY is a fault until its error-reset EMCY (0000h) or the operator's reset (SIGUSR2).\n"
      "  Counters also: frames_in/out, decode_errors, incomplete_cycles, stale_commands,\n"
      "  late_commands, torque_clamped, soft_limit_blocked, safe_entries, rearms, emcy,\n"
      "  nodes_missing, bus_errors, send_failures.\n";
  exo::can_io::CanIoService service;
  return exo::service::run_service(argc, argv, info, service);
}
