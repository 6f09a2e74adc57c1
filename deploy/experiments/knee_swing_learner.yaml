# exo_learner settings for Experiment 1 (deploy/experiments/knee_swing.yaml): the deployed
# learner.yaml with the cost of the one-joint experiment. exo_experiment overrides the
# algorithm, sigma (sqrt(lambda)), seed, rollouts per update and the learned joints.
learner:
  motion_file: knee_swing_trajectory.yaml   # the same motion: section as the scenario
  explore: true
  start_policy: trajectory
  learning:
    joints: [right_knee]
    seed: 1
    sigma: 1.0
    learn_goal: false
    exploration: {shape_rad: 0.02, gain_nm_per_rad: 10.0, goal_rad: 0.02}
    bounds: {mode: clip}
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 10}
    cost:
      w_gain: 1.0e-3
      w_acc: 1.0e-6
      w_via: 100
      w_terminal: 10
      w_force: 0
      joints: leg
      via_reference: desired
      via_points: [{phase_rad: 0.8}, {phase_rad: 2.4}, {phase_rad: 3.9}, {phase_rad: 5.5}]
  intent:
    enabled: false
