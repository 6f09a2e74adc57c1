#!/usr/bin/env bash
# Installs the exo services of one host as systemd units (docs/deployment.md).
#
#   deploy/systemd/install.sh --role sim|rt|learning [options]
#
# Roles:
#   sim       the real-time host on the simulated exoskeleton: exo_sim and the four real-time
#             services (exo-sim.target)
#   rt        the real-time host on the drives: exo_can_io, exo_gait_phase, exo_trajectory,
#             exo_impedance (exo-rt.target)
#   learning  exo_learner on a host of its own (exo-learning.target)
#
# Options:
#   --destdir DIR        stage everything under DIR instead of / (nothing is enabled)
#   --bindir DIR         where the units find the executables [/opt/exo/bin]
#   --copy-bin DIR       copy the executables from DIR into --bindir first [build/bin when it
#                        exists and --bindir is not it]; --no-copy: do not copy
#   --confdir DIR        configuration: config/, profiles/, dds/, site.yaml, exo.env [/etc/exo]
#   --unitdir DIR        systemd units [/etc/systemd/system]
#   --statedir DIR       policies, the learner's checkpoint, the simulator's log [/var/lib/exo]
#   --user NAME          the services' user [exo]; made (useradd --system) when missing
#   --domain N           DDS domain id of the site [0]
#   --rt-addr A          the real-time host's address on the link to the learning host
#   --learner-addr B     the learning host's address (both or neither: without them the
#                        learner runs on the real-time host, over shared memory)
#   --monitor-host M     a host that watches the real-time host with exo_monitor or another
#                        DDS tool (repeatable; sim and rt roles): the real-time services get
#                        `transport: both` (docs/monitoring.md "From another host"); samples
#                        between them stay on shared memory, and the monitoring network cannot
#                        write to them. Not with --learner-addr (the learner would get the
#                        real-time services' samples twice: over the link and directly)
#   --monitor-addr A     the real-time host's address on the monitoring network [--rt-addr]
#   --discovery-server A:P   a Fast DDS Discovery Server for the link, run on the real-time
#                        host by exo-discovery.service (A is --rt-addr)
#   --rt-cpus LIST       CPUAffinity of the real-time services [every CPU]
#   --other-cpus LIST    CPUAffinity of the learner and the discovery server [every CPU]
#   --enable             systemctl daemon-reload and enable the role's target (not with
#                        --destdir)
#   -h, --help           this text
#
# What it changes on the deployed configuration, and why:
#   can_io.safety.rearm  explicit_at_start: a restarted exo_can_io gives no torque until the
#                        operator's `systemctl reload exo-can-io`
#   paths                /var/tmp/exo*, /tmp/exo_logs -> --statedir
#   learner_dds          the link's participant in exo_trajectory and exo_gait_phase, when
#                        --rt-addr/--learner-addr are given
# Exit code 2 on a bad argument, 1 when a step fails; every step is printed.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'; }
fail() { echo "install.sh: $*" >&2; exit 2; }

ROLE="" DESTDIR="" BINDIR=/opt/exo/bin COPY_FROM=auto CONFDIR=/etc/exo
UNITDIR=/etc/systemd/system STATEDIR=/var/lib/exo USER_NAME=exo DOMAIN=0
RT_ADDR="" LN_ADDR="" DISCOVERY="" RT_CPUS="" OTHER_CPUS="" ENABLE=0 MON_HOSTS=() MON_ADDR=""
while (($#)); do
  case "$1" in
    --role) ROLE=${2:-}; shift 2 ;;
    --destdir) DESTDIR=${2:-}; shift 2 ;;
    --bindir) BINDIR=${2:-}; shift 2 ;;
    --copy-bin) COPY_FROM=${2:-}; shift 2 ;;
    --no-copy) COPY_FROM=""; shift ;;
    --confdir) CONFDIR=${2:-}; shift 2 ;;
    --unitdir) UNITDIR=${2:-}; shift 2 ;;
    --statedir) STATEDIR=${2:-}; shift 2 ;;
    --user) USER_NAME=${2:-}; shift 2 ;;
    --domain) DOMAIN=${2:-}; shift 2 ;;
    --rt-addr) RT_ADDR=${2:-}; shift 2 ;;
    --learner-addr) LN_ADDR=${2:-}; shift 2 ;;
    --discovery-server) DISCOVERY=${2:-}; shift 2 ;;
    --monitor-host) MON_HOSTS+=("${2:-}"); shift 2 ;;
    --monitor-addr) MON_ADDR=${2:-}; shift 2 ;;
    --rt-cpus) RT_CPUS=${2:-}; shift 2 ;;
    --other-cpus) OTHER_CPUS=${2:-}; shift 2 ;;
    --enable) ENABLE=1; shift ;;
    -h|--help) usage; exit 0 ;;
    *) fail "unknown argument '$1' (see --help)" ;;
  esac
done

ipv4() { [[ $1 =~ ^([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})\.([0-9]{1,3})$ ]] &&
         ((BASH_REMATCH[1] < 256 && BASH_REMATCH[2] < 256 && BASH_REMATCH[3] < 256 &&
           BASH_REMATCH[4] < 256)); }
case "$ROLE" in sim|rt|learning) ;; "") fail "--role is required: sim, rt or learning" ;;
  *) fail "--role: '$ROLE' is not one of sim, rt, learning" ;; esac
[[ $DOMAIN =~ ^[0-9]+$ ]] && ((DOMAIN <= 232)) || fail "--domain: '$DOMAIN' is not in [0, 232]"
for d in BINDIR CONFDIR UNITDIR STATEDIR; do
  [[ ${!d} == /* ]] || fail "--${d,,}: '${!d}' is not an absolute path"
done
[[ $USER_NAME =~ ^[a-z_][a-z0-9_-]*$ ]] || fail "--user: '$USER_NAME' is not a user name"
if [[ -n $RT_ADDR || -n $LN_ADDR ]]; then
  ipv4 "$RT_ADDR" || fail "--rt-addr: '$RT_ADDR' is not an IPv4 address (give both or neither)"
  ipv4 "$LN_ADDR" || fail "--learner-addr: '$LN_ADDR' is not an IPv4 address (give both or neither)"
fi
[[ $ROLE != learning || -n $RT_ADDR ]] ||
  fail "--role learning needs --rt-addr and --learner-addr: the learner reaches the real-time host over UDP"
if ((${#MON_HOSTS[@]})) || [[ -n $MON_ADDR ]]; then
  [[ $ROLE != learning ]] || fail "--monitor-host: only for the real-time host (roles sim and rt)"
  [[ -z $LN_ADDR ]] ||
    fail "--monitor-host with --learner-addr: the learner would get the real-time services' samples twice (not supported)"
  ((${#MON_HOSTS[@]})) || fail "--monitor-addr needs at least one --monitor-host"
  for m in "${MON_HOSTS[@]}"; do ipv4 "$m" || fail "--monitor-host: '$m' is not an IPv4 address"; done
  MON_ADDR=${MON_ADDR:-$RT_ADDR}
  ipv4 "$MON_ADDR" || fail "--monitor-addr: '$MON_ADDR' is not an IPv4 address (the real-time host's on the monitoring network)"
fi
DISCOVERY_ADDR="" DISCOVERY_PORT=""
if [[ -n $DISCOVERY ]]; then
  DISCOVERY_ADDR=${DISCOVERY%:*} DISCOVERY_PORT=${DISCOVERY##*:}
  ipv4 "$DISCOVERY_ADDR" && [[ $DISCOVERY_PORT =~ ^[0-9]+$ ]] && ((DISCOVERY_PORT > 0 && DISCOVERY_PORT < 65536)) ||
    fail "--discovery-server: '$DISCOVERY' is not ADDR:PORT"
  [[ -n $RT_ADDR && $DISCOVERY_ADDR == "$RT_ADDR" ]] ||
    fail "--discovery-server: runs on the real-time host, so its address is --rt-addr ($RT_ADDR)"
fi
ALL_CPUS="0-$(($(nproc) - 1))"
RT_CPUS=${RT_CPUS:-$ALL_CPUS} OTHER_CPUS=${OTHER_CPUS:-$ALL_CPUS}
for c in "$RT_CPUS" "$OTHER_CPUS"; do
  [[ $c =~ ^[0-9]+(-[0-9]+)?([ ,][0-9]+(-[0-9]+)?)*$ ]] || fail "CPU list '$c' is not like 0-1 or 1,3"
done
if ((ENABLE)) && [[ -n $DESTDIR ]]; then fail "--enable stages nothing: not with --destdir"; fi

step() { echo "install: $*"; }
STAGE=${DESTDIR%/}
CONF=$STAGE$CONFDIR UNITS=$STAGE$UNITDIR STATE=$STAGE$STATEDIR

case $ROLE in
  sim) SERVICES=(exo-sim exo-can-io exo-gait-phase exo-trajectory exo-impedance)
       TARGETS=(exo-rt exo-sim) MAIN=exo-sim.target PROFILE=rt_host.xml ;;
  rt) SERVICES=(exo-can-io exo-gait-phase exo-trajectory exo-impedance)
      TARGETS=(exo-rt) MAIN=exo-rt.target PROFILE=rt_host.xml ;;
  learning) SERVICES=(exo-learner) TARGETS=(exo-learning) MAIN=exo-learning.target
            PROFILE=learner_link.xml ;;
esac
# The learner on the real-time host when there is no link (sim role only: a demo machine).
[[ $ROLE == sim && -z $RT_ADDR ]] && SERVICES+=(exo-learner) && TARGETS+=(exo-learning)
[[ -n $DISCOVERY && $ROLE != learning ]] && SERVICES+=(exo-discovery)

# Executables.
if [[ $COPY_FROM == auto ]]; then
  COPY_FROM=""
  [[ -d $ROOT/build/bin && $(realpath -m "$ROOT/build/bin") != $(realpath -m "$STAGE$BINDIR") ]] &&
    COPY_FROM=$ROOT/build/bin
fi
if [[ -n $COPY_FROM ]]; then
  mkdir -p "$STAGE$BINDIR"
  for s in "${SERVICES[@]}"; do
    [[ $s == exo-discovery ]] && continue
    exe=${s//-/_}
    [[ -x $COPY_FROM/$exe ]] || { echo "install.sh: $COPY_FROM/$exe is not built" >&2; exit 1; }
    install -m 0755 "$COPY_FROM/$exe" "$STAGE$BINDIR/$exe"
  done
  step "executables from $COPY_FROM into $STAGE$BINDIR"
fi
for s in "${SERVICES[@]}"; do
  [[ $s == exo-discovery ]] && continue
  # Staged with the rest, or already where the units will find it.
  [[ -x $STAGE$BINDIR/${s//-/_} || -x $BINDIR/${s//-/_} ]] ||
    { echo "install.sh: no executable ${s//-/_} in $STAGE$BINDIR (build first, or --copy-bin DIR)" >&2; exit 1; }
done
FAST_DISCOVERY_SERVER=""
if [[ -n $DISCOVERY ]]; then
  FAST_DISCOVERY_SERVER=$(command -v fast-discovery-server || command -v fastdds-discovery-server || true)
  [[ -n $FAST_DISCOVERY_SERVER ]] || { echo "install.sh: no fast-discovery-server (apt-get install fastdds-tools)" >&2; exit 1; }
fi

# Configuration: the deployed files, with the state paths moved and the re-arm at start.
mkdir -p "$CONF/config" "$CONF/dds" "$CONF/profiles" "$STATE/policies" "$STATE/learner" "$STATE/logs"
for f in "$ROOT"/deploy/config/*.yaml; do
  sed -e "s#/var/tmp/exo_learner/#$STATEDIR/learner/#g" -e "s#/var/tmp/exo/policies#$STATEDIR/policies#g" \
      -e "s#/tmp/exo_logs/#$STATEDIR/logs/#g" "$f" > "$CONF/config/$(basename "$f")"
done
cp "$ROOT"/deploy/dds/*.xml "$CONF/dds/"
cp "$ROOT"/deploy/profiles/*.yaml "$CONF/profiles/"
cp "$ROOT"/docs/deployment.md "$CONF/deployment.md"  # the units' Documentation=
can_io=$CONF/config/can_io.yaml
sed -i 's/^\(    rearm: \)after_good_commands$/\1explicit_at_start/' "$can_io"
grep -q '^    rearm: explicit_at_start$' "$can_io" ||
  { echo "install.sh: could not set can_io.safety.rearm to explicit_at_start in $can_io" >&2; exit 1; }
# Watched from other hosts: the transport comes from the site file alone (a service's own
# `dds: {transport: shm}` would contradict it, and the service would exit 2 naming the key).
if ((${#MON_HOSTS[@]})); then
  sed -i '/^dds: {transport: shm}$/d' "$CONF"/config/{sim,can_io,gait_phase,trajectory,impedance}.yaml
fi
# The learner reads the remote variant on a learning host (the motion file beside it).
[[ $ROLE == learning ]] && mv "$CONF/config/learner_remote.yaml" "$CONF/config/learner.yaml"
if [[ -n $RT_ADDR && $ROLE != learning ]]; then
  link="learner_dds: {transport: udp, domain_id: $DOMAIN, udp_interfaces: [\"$RT_ADDR\"], initial_peers: [\"$LN_ADDR\"]"
  [[ -n $DISCOVERY ]] && link="learner_dds: {transport: udp, domain_id: $DOMAIN, udp_interfaces: [\"$RT_ADDR\"], discovery_server: \"$DISCOVERY\""
  for f in trajectory gait_phase; do
    grep -q '^learner_dds:' "$CONF/config/$f.yaml" &&
      { echo "install.sh: $f.yaml already has learner_dds" >&2; exit 1; }
    printf '\n# The link to the learning host (install.sh --rt-addr/--learner-addr).\n%s}\n' "$link" \
      >> "$CONF/config/$f.yaml"
  done
fi
step "configuration in $CONF (config/, dds/, profiles/), state in $STATE"

# The site file: what every service of this host shares.
{
  echo "# The site file of this host (deploy/site/, docs/deployment.md): every exo service here"
  echo "# reads it with --site; a key its own file sets too must have the same value."
  if [[ $ROLE == learning ]]; then
    if [[ -n $DISCOVERY ]]; then
      echo "dds: {domain_id: $DOMAIN, transport: udp, udp_interfaces: [\"$LN_ADDR\"], discovery_server: \"$DISCOVERY\"}"
    else
      echo "dds: {domain_id: $DOMAIN, transport: udp, udp_interfaces: [\"$LN_ADDR\"], initial_peers: [\"$RT_ADDR\"]}"
    fi
  elif ((${#MON_HOSTS[@]})); then
    peers=$(printf '"%s", ' "${MON_HOSTS[@]}")
    echo "dds: {domain_id: $DOMAIN, transport: both, udp_interfaces: [\"$MON_ADDR\"], initial_peers: [${peers%, }]}"
  else
    echo "dds: {domain_id: $DOMAIN, transport: shm}"
  fi
  grep -v '^#' "$ROOT/deploy/site/common.yaml" | grep -v '^dds:'
} > "$CONF/site.yaml"
step "site file $CONF/site.yaml"

# Units and the environment file.
render() {
  sed -e "s#@GENERATED@#generated by deploy/systemd/install.sh --role $ROLE from $(basename "$1"); edit the .in file#" \
      -e "s#@BINDIR@#$BINDIR#g" -e "s#@CONFDIR@#$CONFDIR#g" -e "s#@USER@#$USER_NAME#g" \
      -e "s#@DOCDIR@#$CONFDIR#g" -e "s#@RT_CPUS@#$RT_CPUS#g" -e "s#@OTHER_CPUS@#$OTHER_CPUS#g" \
      -e "s#@DDS_PROFILE@#$CONFDIR/dds/$PROFILE#g" -e "s#@FAST_DISCOVERY_SERVER@#$FAST_DISCOVERY_SERVER#g" \
      -e "s#@DISCOVERY_ADDR@#$DISCOVERY_ADDR#g" -e "s#@DISCOVERY_PORT@#$DISCOVERY_PORT#g" "$1"
}
mkdir -p "$UNITS"
for s in "${SERVICES[@]}"; do render "$ROOT/deploy/systemd/$s.service.in" > "$UNITS/$s.service"; done
for t in "${TARGETS[@]}"; do render "$ROOT/deploy/systemd/$t.target.in" > "$UNITS/$t.target"; done
render "$ROOT/deploy/systemd/exo.env.in" > "$CONF/exo.env"
step "units in $UNITS: $(cd "$UNITS" && ls exo-* | tr '\n' ' ')"
step "environment file $CONF/exo.env (Fast DDS profile dds/$PROFILE)"

if [[ -z $DESTDIR ]]; then
  if ! id -u "$USER_NAME" >/dev/null 2>&1; then
    useradd --system --no-create-home --shell /usr/sbin/nologin "$USER_NAME"
    step "user $USER_NAME made"
  fi
  chown -R "$USER_NAME" "$STATEDIR"
fi
if ((ENABLE)); then
  systemctl daemon-reload
  systemctl enable "$MAIN"
  step "enabled $MAIN: systemctl start $MAIN"
fi
step "done: role $ROLE, start with: systemctl start $MAIN"
