# exo_learner on a host other than the real-time services (docs/learning.md, "exo_learner on
# another host"). Start it with:  exo_learner --config deploy/config/learner_remote.yaml
#
# Transport: UDP only (no shared memory across hosts). On the RT host, exo_trajectory and
# exo_gait_phase talk to this learner through a second participant of their own:
#   learner_dds: {transport: udp, udp_interfaces: ["<rt-host-ip>"], initial_peers: ["<this host>"]}
# in their config files (their real-time topics stay on dds: {transport: shm}); here:
#   initial_peers: ["<rt-host-ip>"]
# (docs/architecture.md, "Learner on another host"; tested in two network namespaces). A Fast DDS
# Discovery Server (fastdds-tools: fast-discovery-server -i 0 -l <ip> -p 11811, then
# discovery_server: "<ip>:11811" here and in both learner_dds sections) is the intended option
# for larger networks; its test is disabled: it did not work yet.
# The motion section must be the RT host's trajectory.yaml motion section: copy the file
# beside this one (motion_file is relative to this file).

dds:
  transport: udp
  # initial_peers: ["10.0.0.1"]
  # discovery_server: "10.0.0.1:11811"
  participant_lease_s: 5
  qos: {records: {history_depth: 256}}

learner:
  motion_file: trajectory.yaml
  checkpoint_file: /var/tmp/exo_learner/checkpoint.txt
  progress_file: /var/tmp/exo_learner/progress.jsonl
  learning:
    joints: [right_hip, right_knee, left_hip, left_knee]
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 6}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 5}
    cost:
      joints: leg
      via_points: [{phase_rad: 0.8}, {phase_rad: 2.4}, {phase_rad: 3.9}, {phase_rad: 5.5}]
  intent:
    features: [prev_angle, cuff_force]
    min_points: 400
