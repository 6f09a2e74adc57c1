/// exo_trajectory: the RMPs' desired trajectory and impedance per GaitPhase, the learner's
/// policies applied at heel strikes, one CycleRecord per leg cycle. See trajectory_service.hpp
/// and `exo_trajectory --help`.

#include "service/runner.hpp"
#include "trajectory_service.hpp"

int main(int argc, char** argv) {
  exo::service::ServiceInfo info;
  info.name = "exo_trajectory";
  info.summary =
      "Rhythmic movement primitives (Eq. 16, 23-25) driven by the gait phase: for every GaitPhase\n"
      "sample one DesiredTrajectory (q_d, qd_d, qdd_d, K_P, K_D = xi sqrt(K_P) per joint) with "
      "the\n"
      "SensorFrame's seq and source stamp and the policy and rollout id each leg runs. Policies\n"
      "from exo_learner are validated and applied only at that leg's next heel strike, so a\n"
      "rollout is one gait cycle; at the end of every leg cycle a CycleRecord (the cycle\n"
      "resampled to a fixed number of points) goes to the learner. The accepted mean policy is\n"
      "saved per pilot (atomically) and loaded at start.";
  info.config_help =
      "  trajectory:\n"
      "    pilot: default           names the pilot's policy file <policy_dir>/<pilot>.policy\n"
      "                             ([A-Za-z0-9_.-], 1-64 characters; --pilot overrides)\n"
      "    policy_dir: DIR          where the accepted mean policy is saved (\"\" or absent: not\n"
      "                             saved); a damaged or unfitting file is refused with an error\n"
      "                             line and the default below is used\n"
      "    default_policy:          when the pilot has no usable file:\n"
      "      file: FILE             a policy file (exo-motion-policy format), or else\n"
      "      profile: FILE          imitation of this gait profile (deploy/profiles/*.yaml);\n"
      "                             neither: flat shape, goal 0, constant K_P = kp_initial\n"
      "  motion:                    (every key optional; defaults in "
      "deploy/config/trajectory.yaml)\n"
      "    rmp: {alpha: 25, beta: 6.25, alpha_goal: 2, omega_min_rad_s: 0.5,\n"
      "          omega_max_rad_s: 25, amplitude_max: 3, max_dt_s: 0.02}       Eq. 16, 23, 25\n"
      "    shape_basis: {count: 25, width: 0 (= default for count)}           Eq. 17-18\n"
      "    gain_basis: {count: 10, width: 0}                                  Eq. 24\n"
      "    gains: {kp_min_nm_per_rad: 10, kp_max_nm_per_rad: 300, kp_initial_nm_per_rad: 50,\n"
      "            kd_ratio: 1.0 (xi)}\n"
      "    bounds: {shape_weight_max_abs: 1000, goal_min_rad: [4], goal_max_rad: [4]}\n"
      "    recorder: {points: 100 (2..200), capacity_samples: 3000, min_cycle_s: 0.3,\n"
      "               max_cycle_s: 3.0}\n"
      "    switching: {after_rollout: mean | repeat}\n"
      "    imitation: {harmonics: 10, grid_points: 720}\n"
      "  A Policy is rejected (counter policies_rejected, one log line naming joint, index and\n"
      "  fault; the running policy stays) when a weight vector has the wrong size, a value is not\n"
      "  finite, a gain weight is outside [kp_min, kp_max] (so K_P(phi) could leave it), a shape\n"
      "  weight or goal is outside its bound, or an exploring policy's mean breaks a bound.\n"
      "  ServiceStatus counters: gait_samples, desired_published, stale_samples, seq_restarts\n"
      "  (a GaitPhase seq more than 16 back: exo_can_io restarted, taken), invalid_inputs,\n"
      "  phases_ahead (a GaitPhase seq ahead of every SensorFrame, refused), rejected_frames and\n"
      "  rejected_intents (non-finite values, refused),\n"
      "  unmatched_frames, unmatched_intents, gain_clamped, dt_clamped, policies_received,\n"
      "  policies_rejected, policies_applied, policies_superseded, rollouts_reverted,\n"
      "  cycles_completed, cycles_discarded, record_queue_drops, policy_queue_drops,\n"
      "  policy_saves, policy_save_failures. The message names the gait state, the policy/rollout\n"
      "  of each leg and where the start policy came from. State: configured until the first\n"
      "  GaitPhase, then active.\n";
  info.options = {
      {"pilot", "NAME",
       "the pilot whose policy file is loaded and saved (overrides trajectory.pilot)"},
  };
  exo::trajectory::TrajectoryService service;
  return exo::service::run_service(argc, argv, info, service);
}
