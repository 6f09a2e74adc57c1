# Experiment 2 of the paper (Section 5.2, Figs. 11-14): the full exoskeleton, four joints, on the
# stair descent profile. The start policy imitates the pilot's gait with K_P = 50 N m/rad at every
# phase (motion.gains.kp_initial_nm_per_rad), the lower bound is 10 (kp_min), 40 learning loops
# (one update of each leg per loop), the deployed learner settings (deploy/config/learner.yaml:
# Efficient PI^2-CMA-ES, 6 rollouts per update, goals learned). SAC on the same controller model
# is the baseline.
#   exo_experiment --config deploy/experiments/stair_descent.yaml --out results/stair_descent --jobs 2
#   exo_experiment --config deploy/experiments/stair_descent.yaml --model-mass-error -0.2 --out results/stair_descent_model_error
# Keys: docs/results.md ("Scenario files"). Paths are relative to this file.
experiment:
  name: stair_descent
  profile: ../profiles/stair_descent.yaml
  phase_source: estimator    # exo_gait_phase's oscillators from the foot switches
  intent_source: truth       # the via-point reference: the pilot's intended motion
  controller: impedance
  algorithms: [efficient_pi2_cmaes]
  lambdas: [1]
  seeds: 5
  updates: 40
  warmup_s: 6
  eval_cycles: 3
  sac_baseline: true
  model_mass_error: 0.0
