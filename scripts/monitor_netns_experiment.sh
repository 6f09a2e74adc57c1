#!/bin/bash
# The real-time host watched from another host, by hand (docs/monitoring.md "From another
# host"; the test is test_monitor_netns_processes): the loop as deploy/systemd/install.sh
# --monitor-host installs it (every real-time service `transport: both`) in network namespace
# exr, exo_monitor in exl over UDP only, joined by a veth pair (10.66.0.1 / 10.66.0.2, made
# here and deleted at the end). Prints what a local shared-memory monitor and the remote one
# see, and the UDP packets on exr's loopback (the loop's own samples, if they went over UDP).
# Needs root and a build.
set -u
B=/work/main/build/bin; D=/tmp/mon_exp; rm -rf $D; mkdir -p $D
ip netns del exr 2>/dev/null; ip netns del exl 2>/dev/null
ip netns add exr; ip netns add exl
ip link add vr netns exr type veth peer name vl netns exl
ip -n exr addr add 10.66.0.1/24 dev vr; ip -n exl addr add 10.66.0.2/24 dev vl
for n in exr exl; do ip -n $n link set lo up; done
ip -n exr link set vr up; ip -n exl link set vl up
/work/main/deploy/systemd/install.sh --role sim --bindir $B --no-copy --confdir $D/etc --unitdir $D/units \
  --statedir $D/state --user root --domain 77 --monitor-host 10.66.0.2 --monitor-addr 10.66.0.1 >/dev/null
sed -i 's/explicit_at_start/after_good_commands/' $D/etc/config/can_io.yaml  # no operator here
for s in sim can_io gait_phase trajectory impedance; do
  ip netns exec exr $B/exo_$s --config $D/etc/config/$s.yaml --site $D/etc/site.yaml 2>$D/$s.log &
  sleep 1.5
done
sleep 3
echo "dds: {domain_id: 77, transport: udp, udp_interfaces: [\"10.66.0.2\"], initial_peers: [\"10.66.0.1\"]}" > $D/mon.yaml
echo "dds: {domain_id: 77, transport: shm}" > $D/mon_local.yaml
echo "=== local monitor (shm) status"; ip netns exec exr $B/exo_monitor status --duration 3 --config $D/mon_local.yaml --log-level warn | tail -7
echo "=== remote monitor status"; ip netns exec exl $B/exo_monitor status --duration 3 --config $D/mon.yaml --log-level warn | tail -7
echo "=== remote monitor list"; ip netns exec exl $B/exo_monitor list --duration 4 --config $D/mon.yaml --log-level warn | head -30
echo "=== remote hz"; ip netns exec exl $B/exo_monitor hz SensorFrame --duration 4 --config $D/mon.yaml --log-level warn | tail -2
echo "=== lo packets in exr"; a=$(ip netns exec exr cat /sys/class/net/lo/statistics/tx_packets); sleep 2; b=$(ip netns exec exr cat /sys/class/net/lo/statistics/tx_packets); echo "lo tx/s $(( (b-a)/2 ))"
kill $(jobs -p) 2>/dev/null; wait
ip netns del exr; ip netns del exl
