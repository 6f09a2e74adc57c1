# exo_learner on a host other than the real-time services (docs/learning.md, "exo_learner on
# another host"). Start it with:  exo_learner --config deploy/config/learner_remote.yaml
#
# Transport: UDP only (no shared memory across hosts). Discovery, pick one:
#  - multicast on a shared LAN: nothing more to set;
#  - unicast peers: initial_peers: ["<rt-host-ip>"] (and the RT host's bridge participant lists
#    this host), or the profiles in deploy/dds/learner_link.xml;
#  - a Fast DDS Discovery Server (package fastdds-tools): on one host run
#      fastdds discovery -i 0 -l <server-ip> -p 11811        (fast-discovery-server underneath)
#    and give every participant, here and on the RT host, dds: {discovery_server: "<server-ip>:11811"}.
#    Clients of a server and participants using simple discovery do not see each other.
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
    shape_gain: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 10}
    goal: {algorithm: efficient_pi2_cmaes, rollouts_per_update: 5}
    cost:
      joints: leg
      via_points: [{phase_rad: 0.8}, {phase_rad: 2.4}, {phase_rad: 3.9}, {phase_rad: 5.5}]
  intent:
    features: [prev_angle, cuff_force]
    min_points: 400
