# exo_impedance on the real-time host (exo::impedance::ImpedanceConfig::from_config). All keys:
# exo_impedance --help. Every key is optional; the `impedance:` values are the code's defaults.
# The `control:` section is that of deploy/config/control_defaults.yaml, which gives the reason
# for each value (tests/unit/impedance checks that the two agree; the one difference from the
# code's defaults is the model's thigh length, as noted there).
log: {level: info}
rt: {fifo_priority: 75, io_fifo_priority: 65, lock_memory: true}
dds: {transport: shm}

impedance:
  # exo_can_io applies the command for frame n at SYNC n+1 if it is there in time, still at
  # SYNC n+2 (late, counted), and goes to its safe state after that (command_timeout_cycles 2).
  # So every frame is answered within trajectory_wait_us of its arrival here, whatever the
  # chain gait -> trajectory does; a trajectory slower than that is not waited for.
  trajectory_wait_us: 500        # wait for the frame's own DesiredTrajectory
  max_trajectory_age_cycles: 3   # else the newest one if at most 3 seq older, else the hold
  frame_wait_us: 100             # a trajectory whose frame was lost here: wait this long, then
  max_frame_age_cycles: 2        # use the latest frame if at most 2 seq older
  sensor_timeout_ms: 10          # no SensorFrame this long: zero torque (ramps back in after)

control:
  controller: impedance        # impedance (Eq. 5 with computed-torque u_com) | sac (baseline)
  nominal_period_s: 0.001      # cycle period used when a sample's dt is missing or invalid
  xi: 1.0                      # K_D = xi sqrt(K_P) for the gains the controller sets itself
                               # (hold); hip zeta ~ 0.5, knee ~ 1.5 at 10 N m/rad
  friction_compensation: true  # model friction f_hat in u_com (at qd_d) and in SAC (at qd)

  gains:                       # accepted range of the per-cycle gains from DesiredTrajectory;
                               # negative or non-finite -> hold that cycle, above max -> clamped
    kp_max_nm_rad: {hip: 500.0, knee: 500.0}   # top of the range the stability test covers
    kd_max_nms_rad: {hip: 60.0, knee: 12.0}    # the knee's derivative loop oscillates from
                               # K_D ~ 15 on (light shank against ~7 ms of velocity-filter,
                               # drive and sampling delay); the hip is stable beyond 60

  hold:                        # fallback when DesiredTrajectory is late or rejected
    kp_nm_rad: 10.0            # lower bound of the gain range (the paper, Sect. 5.2); K_D from xi

  sac:                         # Sensitivity Amplification Control (docs/control.md)
    alpha: 3.0                 # amplification > 1: the pilot feels ~1/alpha of the machine's
                               # dynamics (measured relation and limits: docs/control.md)
    acceleration_filter:       # 2nd-order low-pass differentiator of the measured velocity
      cutoff_hz: 40.0          # delay ~ 2 zeta / (2 pi fc) = 5.6 ms; higher -> noisier torque
      damping_ratio: 0.707     # Butterworth

  switch_rate_nm_s: 200.0      # bumpless switching: a mode change moves the torque at most
                               # this fast (a 40 N m jump ramps out in 0.2 s)

  torque_limit_nm:             # applied last inside the controller; exo_can_io clamps again
    hip: 60.0                  # rated joint torque of the drives (deploy/config/frame_map.yaml)
    knee: 60.0

  model:                       # the controller's OWN exoskeleton model (LegParams::from_config);
                               # the same LEAD-like estimates as the simulator's true exo by
                               # default (deploy/config/sim_physics.yaml, exo.leg)
    thigh:
      mass_kg: 3.0
      length_m: 0.42875        # adjusted to the wearer's thigh (0.245 x 1.75 m), as on the device
      com_m: 0.17
      inertia_kgm2: 0.060
    shank:
      mass_kg: 1.6
      length_m: 0.43
      com_m: 0.22
      inertia_kgm2: 0.030
    friction:
      hip: {viscous_nms_rad: 0.8, coulomb_nm: 1.0, smoothing_rad_s: 0.05}
      knee: {viscous_nms_rad: 0.6, coulomb_nm: 1.5, smoothing_rad_s: 0.05}
    gravity_m_s2: 9.81
