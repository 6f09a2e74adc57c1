/// exo_impedance: the low-level controller, one JointCommand per SensorFrame. See
/// impedance_core.hpp, impedance_service.hpp and `exo_impedance --help`.

#include "impedance_service.hpp"
#include "service/runner.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_impedance";
  info.summary =
      "Low-level controller: for every SensorFrame one JointCommand with the frame's seq and\n"
      "source stamp, computed from the frame and the DesiredTrajectory of the same seq by the\n"
      "configured controller (variable impedance + computed-torque u_com, Eq. 5; or SAC), then\n"
      "the torque limits. A frame whose DesiredTrajectory has not arrived within\n"
      "impedance.trajectory_wait_us is commanded at once with the newest trajectory if it is at\n"
      "most max_trajectory_age_cycles away, else in the low-gain hold; with no trajectory that\n"
      "recent at all, frames go to the hold on arrival without waiting. So exo_can_io gets its\n"
      "command in time whatever exo_trajectory does. No SensorFrame for sensor_timeout_ms: zero\n"
      "torque, nothing published; when frames return the torque ramps in from zero (bumpless).";
  info.config_help =
      "  impedance:                      (every key optional; shipped values in\n"
      "                                   deploy/config/impedance.yaml)\n"
      "    trajectory_wait_us: 500        wait for a frame's DesiredTrajectory, from the frame's\n"
      "                                   arrival (0..5000, below control.nominal_period_s)\n"
      "    max_trajectory_age_cycles: 3   newest trajectory usable for a late one (0..15 seq)\n"
      "    frame_wait_us: 100             a DesiredTrajectory whose SensorFrame has not come is\n"
      "                                   commanded after this wait (0..5000, below the\n"
      "                                   nominal period) with the latest frame ...\n"
      "    max_frame_age_cycles: 2        ... if that frame is at most this many seq older\n"
      "    sensor_timeout_ms: 10          no SensorFrame this long -> zero torque (1..10000,\n"
      "                                   at least two nominal periods)\n"
      "  control:                        the controller (exo::control::ControlConfig; every key\n"
      "                                   and its reason: deploy/config/control_defaults.yaml)\n"
      "    controller: impedance | sac    (impedance). SAC uses no DesiredTrajectory: every\n"
      "                                   frame is commanded on arrival.\n"
      "    nominal_period_s: 0.001, xi: 1.0, friction_compensation: true,\n"
      "    switch_rate_nm_s: 200          bumpless switching: largest torque rate of a switch\n"
      "    gains: {kp_max_nm_rad: {hip: 500, knee: 500}, kd_max_nms_rad: {hip: 60, knee: 12}}\n"
      "                                   K_P, K_D above their maxima are clamped (counted);\n"
      "                                   negative or non-finite -> hold that cycle\n"
      "    hold: {kp_nm_rad: 10}          stiffness of the low-gain hold, K_D = xi sqrt(K_P)\n"
      "    sac: {alpha: 3.0, acceleration_filter: {cutoff_hz: 40, damping_ratio: 0.707}}\n"
      "    torque_limit_nm: {hip: 60, knee: 60}   applied last (exo_can_io clamps again)\n"
      "    model: {thigh: {mass_kg, length_m, com_m, inertia_kgm2}, shank: {...},\n"
      "            friction: {hip|knee: {viscous_nms_rad, coulomb_nm, smoothing_rad_s}},\n"
      "            gravity_m_s2}           the controller's own model for u_com and SAC\n"
      "  JointCommand.mode: the controller mode that produced the torque: MODE_IMPEDANCE,\n"
      "  MODE_SAC, MODE_HOLD (also for a cycle with a rejected reference), or MODE_ZERO_TORQUE\n"
      "  for a cycle with a non-finite measurement or result. A switch reports the new mode\n"
      "  from its first cycle while its torque ramps at switch_rate_nm_s.\n"
      "  ServiceStatus state: configured (no SensorFrame yet), active (tracking: frame and\n"
      "  trajectory of one seq; or bridging: a trajectory or frame reused within the age\n"
      "  limits), degraded (hold: \"trajectory late: hold\"; or \"SensorFrame stopped: zero\n"
      "  torque\"). The message also gives the DesiredTrajectory deadline misses (DDS QoS)\n"
      "  and says \"no live writer\" when no DesiredTrajectory writer is alive.\n"
      "  Counters: frames, trajectories, commands, matched, trajectory_late (frames commanded\n"
      "  without their own trajectory: late, lost or none), trajectory_reused, hold_commands,\n"
      "  hold_entries, frame_reused, frames_after_command and trajectories_after_command\n"
      "  (arrived after their seq was commanded; never a second command), trajectories_unused,\n"
      "  sensor_timeouts, seq_restarts (SensorFrame seq started again lower),\n"
      "  command_queue_drops; from the controller: saturated_cycles, rejected_measurements,\n"
      "  rejected_references, clamped_gains, non_finite_outputs, mode_switches; from DDS:\n"
      "  trajectory_deadline_misses, frame_deadline_misses.\n"
      "  SIGUSR2 does nothing here.\n";
  exo::impedance::ImpedanceService service;
  return exo::service::run_service(argc, argv, info, service);
}
