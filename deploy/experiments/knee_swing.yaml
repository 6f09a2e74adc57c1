# Experiment 1 of the paper (Section 5.1, Figs. 9-10): one knee joint, the pilot seated, the
# right shank swinging (deploy/profiles/seated_knee_swing.yaml). PI^2, PI^BB and Efficient
# PI^2-CMA-ES from initial exploration magnitudes lambda = 1, 10 and 50, 10 seeds each.
#   exo_experiment --config deploy/experiments/knee_swing.yaml --out results/knee_swing --jobs 2
#   scripts/plot_experiment.sh results/knee_swing
# Keys: docs/results.md ("Scenario files"). Paths are relative to this file.
experiment:
  name: knee_swing
  profile: ../profiles/seated_knee_swing.yaml
  trajectory_file: knee_swing_trajectory.yaml   # goal bounds that admit the seated pose
  learner_file: knee_swing_learner.yaml   # cost and exploration; motion_file: the file above
  phase_source: truth        # seated: no foot contact to estimate the phase from
  intent_source: truth       # the via-point reference: the pilot's intended swing
  controller: impedance
  algorithms: [pi2, pibb, efficient_pi2_cmaes]
  lambdas: [1, 10, 50]
  seeds: 10
  updates: 40
  rollouts_per_update: 10    # K of Stulp & Sigaud 2012 and the paper
  joints: [right_knee]
  learn_goal: false          # shape and gain only: the swing's goal is the seat's geometry
  warmup_s: 4
  eval_cycles: 2
  convergence_band: 0.05
