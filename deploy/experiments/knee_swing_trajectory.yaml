# Trajectory settings of Experiment 1 (deploy/experiments/knee_swing.yaml): the deployed
# deploy/config/trajectory.yaml with goal bounds that admit the seated pose (hip held at 90 deg,
# knee hanging at 90 deg); exo_experiment imitates the scenario profile, not the one named here.
# file. The `motion:` section is shared with exo_learner (it proposes policies inside the same
# bounds this service enforces), so deploy/config/learner.yaml reads this file's motion section.
log: {level: info}
rt: {fifo_priority: 70, io_fifo_priority: 60, lock_memory: true}
dds: {transport: shm}
trajectory:
  pilot: default
  policy_dir: ""
  default_policy:
    profile: ../profiles/seated_knee_swing.yaml   # imitation of the pilot's gait (Section 3.4)
motion:
  rmp: {alpha: 25.0, beta: 6.25, alpha_goal: 2.0, omega_min_rad_s: 0.5, omega_max_rad_s: 25.0,
        amplitude_max: 3.0, max_dt_s: 0.02}
  shape_basis: {count: 25}
  gain_basis: {count: 10}
  gains: {kp_min_nm_per_rad: 10.0, kp_max_nm_per_rad: 300.0, kp_initial_nm_per_rad: 50.0,
          kd_ratio: 1.0}
  bounds:
    shape_weight_max_abs: 1000.0
    goal_min_rad: [-0.6, -0.1, -0.6, -0.1]   # R hip, R knee, L hip, L knee
    goal_max_rad: [1.7, 1.7, 1.7, 1.7]   # seated: hip 1.571 rad
  recorder: {points: 100, capacity_samples: 3000, min_cycle_s: 0.3, max_cycle_s: 3.0}
  switching: {after_rollout: mean}
  imitation: {harmonics: 10, grid_points: 720}
