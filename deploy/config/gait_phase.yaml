# exo_gait_phase (exo::gait_phase::GaitPhaseConfig::from_config): the defaults built into the
# code, so this file documents them. Every key is optional. Phase estimator: Eq. 12-15 and 19,
# common/gait/phase_estimator.hpp; intent model: Eq. 6-11, common/learning/spgp/.
log: {level: info}
rt: {fifo_priority: 72, io_fifo_priority: 62, lock_memory: true}   # between can_io and trajectory
dds: {transport: shm}

gait_phase:
  coupling:                    # Eq. 12-13: same leg in phase, the two legs in anti-phase
    kappa: 1.0                 # coupling strength [1/s]
    knee_phase_bias_rad: 0.0   # knee phase lead over the hip of its leg [rad]
  reset:                       # smooth phase reset at heel strike (Eq. 14)
    time_constant_s: 0.03      # critically damped correction
    max_rate_fraction: 0.6     # correction rate at most this fraction of omega, in (0, 1)
  frequency:                   # Eq. 15
    nominal_period_s: 1.2      # stride period before the first measurement
    gain: 0.8                  # K, in (0, 1]
    min_period_s: 0.6          # stride periods outside [min, max] are rejected and counted
    max_period_s: 2.0
  contacts:
    debounce_s: 0.015          # foot-switch debounce hold time
  events:
    miss_tolerance: 0.35       # overdue fraction of a stride before a heel strike is missed
    stop_timeout_s: 2.0        # no heel strike for this long -> standing
    start_steps: 2             # heel strikes that confirm walking
  amplitude:                   # canonical system, Eq. 19
    tau_s: 1.0
    mu: 4.0
    r0: [1.0, 1.0, 1.0, 1.0]   # per joint while walking: R hip, R knee, L hip, L knee
    standing_phase_decay_s: 0.3
  features: [prev_angle, cuff_force]   # SPGP input x = (q_{k-1}, F); an IntentModel must have
                                       # input_dim equal to the number of features
  fallback_variance_rad2: 0.25 # until a model is accepted: intent = measured q, this variance,
                               # model_id 0
