#!/usr/bin/env bash
# Soak and load (issue 10): the whole system as deployed (exo_sim, exo_can_io, exo_gait_phase,
# exo_trajectory, exo_impedance, exo_learner learning online) at 1 kHz on one host, with a CPU
# hog on the second core, for N seconds after a warm-up. Reports per process:
#   - resident memory (VmRSS) at the start and the end of the window, and its growth;
#   - deadline misses over the window (ServiceStatus, from exo_monitor --json), per second;
#   - the end-to-end latency percentiles (SYNC stamp -> JointCommand in exo_can_io, its
#     event=command_latency line at shutdown, whole run);
#   - learner updates completed; with --audit, the real-time audit of every service
#     (tests/tools/rt_audit_preload.cpp: allocations, frees and locks on its real-time thread).
# Exit status 1 when a service died, a real-time service's resident memory grew by more than
# --max-rt-growth-kb (its memory is locked and preallocated: it must not grow), the learner's
# by more than --max-learner-growth-mb (its data window and model are bounded), or the audit
# found anything; 2 on bad arguments.
#
#   scripts/soak.sh [--seconds N] [--warmup S] [--build DIR] [--no-hog] [--audit]
#                   [--max-rt-growth-kb K] [--max-learner-growth-mb M] [--keep]
#
# Defaults: 600 s measured after 15 s of warm-up, build/, the hog on, 512 kB, 32 MB. The
# CI-sized run is ctest's test_soak_minute (--seconds 60 --audit). Needs a built tree.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BUILD="$ROOT/build"
WINDOW=600
WARMUP=15
HOG=1
AUDIT=0
KEEP=0
MAX_RT_KB=512
MAX_LEARNER_MB=32
usage() { sed -n '2,21p' "$0"; }
while (($#)); do
  case "$1" in
    --seconds) WINDOW=$2; shift 2 ;;
    --warmup) WARMUP=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --no-hog) HOG=0; shift ;;
    --audit) AUDIT=1; shift ;;
    --keep) KEEP=1; shift ;;
    --max-rt-growth-kb) MAX_RT_KB=$2; shift 2 ;;
    --max-learner-growth-mb) MAX_LEARNER_MB=$2; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "soak: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
for v in WINDOW WARMUP MAX_RT_KB MAX_LEARNER_MB; do
  [[ "${!v}" =~ ^[0-9]+$ && "${!v}" -gt 0 ]] || { echo "soak: $v must be a positive integer, got '${!v}'" >&2; exit 2; }
done
SERVICES=(exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance exo_learner)
for exe in "${SERVICES[@]}" exo_monitor; do
  [[ -x "$BUILD/bin/$exe" ]] || { echo "soak: $BUILD/bin/$exe is not built" >&2; exit 2; }
done
AUDIT_LIB="$BUILD/lib/librt_audit.so"
if ((AUDIT)) && [[ ! -f "$AUDIT_LIB" ]]; then
  echo "soak: --audit needs $AUDIT_LIB (ninja -C $BUILD rt_audit)" >&2; exit 2
fi

DOMAIN=$((100 + $$ % 100))
WORK=$(mktemp -d /tmp/exo_soak.XXXXXX)
LOGS="$WORK/logs"
mkdir -p "$LOGS"
LAUNCH_PID="" MONITOR_PID="" HOG_PID=""
cleanup() {
  [[ -n "$HOG_PID" ]] && kill "$HOG_PID" 2>/dev/null
  [[ -n "$LAUNCH_PID" ]] && { kill -TERM "$LAUNCH_PID" 2>/dev/null; wait "$LAUNCH_PID" 2>/dev/null; }
  [[ -n "$MONITOR_PID" ]] && { kill -TERM "$MONITOR_PID" 2>/dev/null; wait "$MONITOR_PID" 2>/dev/null; }
  if ((KEEP)); then echo "soak: kept $WORK"; else rm -rf "$WORK"; fi
}
trap cleanup EXIT
trap 'echo "soak: interrupted"; exit 130' INT TERM

# The deployed configuration on a private domain; files of this run in the work directory.
cp -r "$ROOT/deploy" "$WORK/deploy"
CFG="$WORK/deploy/config"
for f in "$CFG"/{sim,can_io,gait_phase,trajectory,impedance}.yaml; do
  sed -i '/^dds:/d' "$f"
  echo "dds: {transport: shm, domain_id: $DOMAIN}" >> "$f"
done
sed -i "s|^dds:|dds:\n  domain_id: $DOMAIN|" "$CFG/learner.yaml"
sed -i "s|^\(  policy_dir:\).*|\1 \"\"|" "$CFG/trajectory.yaml"
sed -i "s|^\(  ground_truth_csv:\).*|\1 \"\"|" "$CFG/sim.yaml"   # 10 min at 1 kHz: not needed
sed -i "s|^\(  checkpoint_file:\).*|\1 $WORK/checkpoint.txt|; s|^\(  progress_file:\).*|\1 $WORK/progress.jsonl|" \
  "$CFG/learner.yaml"

rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status" 2>/dev/null || echo 0; }

echo "soak: ${WINDOW} s after ${WARMUP} s warm-up, hog $( ((HOG)) && echo on || echo off), audit $( ((AUDIT)) && echo on || echo off), domain $DOMAIN, work $WORK"
"$BUILD/bin/exo_monitor" --json --counters --config <(echo "dds: {transport: shm, domain_id: $DOMAIN}") \
  > "$LOGS/monitor.jsonl" 2>/dev/null &
MONITOR_PID=$!
ENVV=()
((AUDIT)) && ENVV=("LD_PRELOAD=$AUDIT_LIB" "EXO_RT_AUDIT_FILE=$WORK/rt_audit.txt")
env "${ENVV[@]}" "$ROOT/deploy/launch.sh" --bin "$BUILD/bin" --config-dir "$CFG" --log-dir "$LOGS" \
  --seconds $((WARMUP + WINDOW + 20)) --services "${SERVICES[*]}" > "$LOGS/launch.out" 2>&1 &
LAUNCH_PID=$!
for _ in $(seq 600); do
  (($(grep -c " active (pid " "$LOGS/launch.out" 2>/dev/null || true) >= ${#SERVICES[@]})) && break
  kill -0 "$LAUNCH_PID" 2>/dev/null || break
  sleep 0.1
done
if (($(grep -c " active (pid " "$LOGS/launch.out" 2>/dev/null || true) < ${#SERVICES[@]})); then
  echo "soak: the services did not all start; launch said:"; tail -20 "$LOGS/launch.out"; exit 1
fi
sleep "$WARMUP"
if ((HOG)); then
  # The hog: a busy loop on the second core at normal priority (the services float).
  if (($(nproc) > 1)); then taskset -c 1 bash -c 'while :; do :; done' & else bash -c 'while :; do :; done' & fi
  HOG_PID=$!
fi
declare -A PID RSS0 RSS1
for s in "${SERVICES[@]}"; do
  PID[$s]=$(sed -n "s/^launch: $s active (pid \([0-9]*\),.*/\1/p" "$LOGS/launch.out" | head -1)
  RSS0[$s]=$(rss_kb "${PID[$s]}")
done
T0=$(date +%s%N)
MON0=$(wc -l < "$LOGS/monitor.jsonl")
ELAPSED=0
while ((ELAPSED < WINDOW)); do
  sleep $((WINDOW - ELAPSED < 30 ? WINDOW - ELAPSED : 30))
  ELAPSED=$((($(date +%s%N) - T0) / 1000000000))
  ((WINDOW >= 120)) && echo "soak: ${ELAPSED}/${WINDOW} s, updates $(grep -c '"update"' "$WORK/progress.jsonl" 2>/dev/null || echo 0)"
done
for s in "${SERVICES[@]}"; do RSS1[$s]=$(rss_kb "${PID[$s]}"); done
MON1=$(wc -l < "$LOGS/monitor.jsonl")
[[ -n "$HOG_PID" ]] && { kill "$HOG_PID" 2>/dev/null; wait "$HOG_PID" 2>/dev/null; HOG_PID=""; }
DIED=$(grep -h "launch: .* exited" "$LOGS/launch.out" || true)
kill -TERM "$LAUNCH_PID" 2>/dev/null; wait "$LAUNCH_PID" 2>/dev/null; LAUNCH_PID=""
sleep 1
kill -TERM "$MONITOR_PID" 2>/dev/null; wait "$MONITOR_PID" 2>/dev/null; MONITOR_PID=""

status=0
if [[ -n "$DIED" ]]; then echo "soak: FAIL: a service died during the window: $DIED"; status=1; fi
echo "== resident memory (VmRSS), start -> end of the ${WINDOW} s window"
for s in "${SERVICES[@]}"; do
  growth=$((RSS1[$s] - RSS0[$s]))
  limit=$MAX_RT_KB
  [[ $s == exo_learner ]] && limit=$((MAX_LEARNER_MB * 1024))
  verdict=ok
  if ((RSS1[$s] == 0)); then verdict="FAIL (not running)"; status=1
  elif ((growth > limit)); then verdict="FAIL (limit ${limit} kB)"; status=1; fi
  printf '  %-15s %8d kB -> %8d kB  growth %+7d kB  %s\n' "$s" "${RSS0[$s]}" "${RSS1[$s]}" "$growth" "$verdict"
done
echo "== deadline misses over the window (ServiceStatus)"
python3 - "$LOGS/monitor.jsonl" "$MON0" "$MON1" "$WINDOW" <<'EOF'
import json, sys
path, first_line, last_line, window = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), float(sys.argv[4])
first, last = {}, {}
for i, line in enumerate(open(path)):
    try:
        s = json.loads(line)
    except ValueError:
        continue
    name = s.get("service", "?")
    if i < first_line:
        first[name] = s
    elif i < last_line:
        last[name] = s
for name in sorted(last):
    a, b = first.get(name, {}), last[name]
    misses = b.get("deadline_misses", 0) - a.get("deadline_misses", 0)
    gaps = b.get("seq_gaps", 0) - a.get("seq_gaps", 0)
    ca, cb = a.get("counters", {}), b.get("counters", {})
    extra = " ".join(f"{k} {cb[k] - ca.get(k, 0)}" for k in
                     ("late_commands", "missed_commands", "watchdog_trips", "hold_cycles")
                     if k in cb)
    print(f"  {name:15s} {misses:7d} misses ({misses / window:6.2f}/s)  seq_gaps {gaps:6d}  {extra}")
EOF
LAT=$(grep -h "event=command_latency" "$LOGS/exo_can_io.log" 2>/dev/null | tail -1)
echo "== end-to-end latency (SYNC stamp -> JointCommand in exo_can_io, whole run)"
if [[ -n "$LAT" ]]; then
  echo "  $(grep -o 'count=[0-9]*.*' <<<"$LAT")"
else
  echo "  soak: FAIL: no event=command_latency line from exo_can_io"; status=1
fi
echo "== learning"
echo "  updates completed: $(grep -c '"update"' "$WORK/progress.jsonl" 2>/dev/null || echo 0)"
if ((AUDIT)); then
  echo "== real-time audit (allocations, frees, locks on each real-time thread)"
  n=0
  while read -r line; do
    echo "  $line"; n=$((n + 1))
    grep -q "allocations=0 bytes=0 frees=0 locks=0 " <<<"$line" || status=1
  done < <(grep -h "^rt_audit " "$WORK/rt_audit.txt" 2>/dev/null)
  if ((n < ${#SERVICES[@]})); then echo "  soak: FAIL: $n of ${#SERVICES[@]} services reported"; status=1; fi
fi
if ((status == 0)); then echo "soak: PASS"; else echo "soak: FAIL"; fi
exit $status
