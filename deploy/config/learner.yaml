# exo_learner (exo::learner::LearnerServiceConfig::from_config, services/learner/): online
# learning of the RMP policy (docs/learning.md) and of the SPGP intent model. Keys not given
# take the defaults shown by `exo_learner --help`.
#
# The parameter vector (basis counts) and the bounds every Policy is clipped to and validated
# against come from the trajectory service's `motion:` section: read here from
# trajectory.yaml (this directory), so the two services cannot disagree. A learner on another
# host needs a copy of that file (learner_remote.yaml).

dds:
  transport: shm             # same host as the real-time services; see learner_remote.yaml
  qos: {records: {history_depth: 256}}   # CycleRecords wait while the learner is busy

learner:
  motion_file: trajectory.yaml
  explore: true
  start_policy: trajectory   # learn from exo_trajectory's start policy (the pilot's saved one,
                             # else imitation of the gait profile); flat: shape 0, goals
                             # initial_goal_rad, gains kp_initial
  checkpoint_file: /var/tmp/exo_learner/checkpoint.txt   # resumed at start; --fresh ignores it
  progress_file: /var/tmp/exo_learner/progress.jsonl     # one JSON line per update
  learning:
    joints: [right_hip, right_knee, left_hip, left_knee]  # one learner per leg
    seed: 1
    sigma: 1.0
    cycles_per_sequence: 4   # goal rollout = 4 cycles of a leg with the goal sample held
    learn_goal: true
    exploration: {shape_rad: 0.02, gain_nm_per_rad: 10.0, goal_rad: 0.02}
    bounds: {mode: clip}     # ranges: motion.gains and motion.bounds (trajectory.yaml)
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 6}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 5}
    cost:
      w_gain: 1.0e-3           # the gain term (Eq. 26) dominates the stride-to-stride noise of
                               # the others: the cost falls within minutes (docs/learning.md)
      w_acc: 1.0e-6
      w_via: 100
      w_terminal: 10
      w_force: 0
      joints: leg
      via_reference: desired
      via_points: [{phase_rad: 0.8}, {phase_rad: 2.4}, {phase_rad: 3.9}, {phase_rad: 5.5}]
  intent:
    enabled: true
    features: [prev_angle, cuff_force]   # = gait_phase.features in gait_phase.yaml
    window_points: 2000
    min_points: 400
    train_every_cycles: 20
    training: {num_inducing: 50, max_iterations: 100}
