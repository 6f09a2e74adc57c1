#!/usr/bin/env bash
# End-to-end latency of the running five-process loop (exo_sim, exo_can_io, exo_gait_phase,
# exo_trajectory, exo_impedance on the flat-walking profile, default policy): from a
# SensorFrame's source stamp (the SYNC) to the arrival of the JointCommand of that seq in
# exo_can_io, p50/p99/p99.9/max over the run (exo_can_io's event=command_latency line at
# shutdown), deadline misses and late/missed commands (ServiceStatus via exo_monitor), CPU use
# per process over the measured window. Once over shared memory, once over UDP (loopback), then
# the same chain as function calls in one process (bench_loop_inprocess); prints the ratios.
#
#   tests/bench/bench_loop_latency.sh [--seconds N] [--build DIR] [--transports "shm udp"]
#
# Needs a built tree (default build/: bin/exo_*, bench/bench_loop_inprocess). Runs the
# deployed configuration (deploy/config) on a private DDS domain, in a copy of deploy/.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
BUILD="$ROOT/build"
SECONDS_TO_MEASURE=60
TRANSPORTS="shm udp"
while (($#)); do
  case "$1" in
    --seconds) SECONDS_TO_MEASURE=$2; shift 2 ;;
    --build) BUILD=$2; shift 2 ;;
    --transports) TRANSPORTS=$2; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "bench_loop_latency: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
for exe in exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance exo_monitor; do
  [[ -x "$BUILD/bin/$exe" ]] || { echo "bench_loop_latency: $BUILD/bin/$exe is not built" >&2; exit 2; }
done
WARMUP=8          # start-up and walking detection before the CPU window opens
DOMAIN=$((150 + $$ % 80))
WORK=$(mktemp -d /tmp/exo_loop_bench.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
CLK_TCK=$(getconf CLK_TCK)
SERVICES=(exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance)

cpu_ticks() {  # pid -> utime + stime
  awk '{print $14 + $15}' "/proc/$1/stat" 2>/dev/null || echo 0
}

declare -A P50 P99
run_transport() {
  local transport=$1
  local deploy="$WORK/$transport/deploy" logs="$WORK/$transport/logs"
  mkdir -p "$WORK/$transport" "$logs"
  cp -r "$ROOT/deploy" "$deploy"
  for f in "$deploy"/config/{sim,can_io,gait_phase,trajectory,impedance}.yaml; do
    sed -i '/^dds:/d' "$f"
    echo "dds: {transport: $transport, domain_id: $DOMAIN}" >> "$f"
  done
  # No learner here; no policy file of a previous run; the ground truth stays in the work dir.
  sed -i "s|^\(  policy_dir:\).*|\1 \"\"|" "$deploy/config/trajectory.yaml"
  sed -i "s|^\(  ground_truth_csv:\).*|\1 $logs/sim_truth.csv|" "$deploy/config/sim.yaml"

  echo "== $transport: $SECONDS_TO_MEASURE s measured after $WARMUP s warm-up"
  "$BUILD/bin/exo_monitor" --json --counters --config <(echo "dds: {transport: $transport, domain_id: $DOMAIN}") \
    > "$logs/monitor.jsonl" 2>/dev/null &
  local monitor=$!
  EXO_LOG_DIR="$logs" "$ROOT/deploy/launch.sh" --bin "$BUILD/bin" --config-dir "$deploy/config" \
    --seconds $((WARMUP + SECONDS_TO_MEASURE + 3)) --log-dir "$logs" \
    --services "${SERVICES[*]}" > "$logs/launch.out" 2>&1 &
  local launcher=$!
  # The window opens WARMUP s after the last service is active (the launcher starts them one
  # after the other, each once the previous one is up).
  for _ in $(seq 600); do
    (($(grep -c " active (pid " "$logs/launch.out" 2>/dev/null || true) >= ${#SERVICES[@]})) && break
    sleep 0.1
  done
  sleep "$WARMUP"
  declare -A pid0 t0
  for s in "${SERVICES[@]}"; do
    # The pid the launcher started (its "active (pid N," line).
    pid0[$s]=$(sed -n "s/^launch: $s active (pid \([0-9]*\),.*/\1/p" "$logs/launch.out" | head -1)
    t0[$s]=$(cpu_ticks "${pid0[$s]:-0}")
  done
  sleep "$SECONDS_TO_MEASURE"
  local cpu_line=""
  for s in "${SERVICES[@]}"; do
    local t1; t1=$(cpu_ticks "${pid0[$s]:-0}")
    if [[ -z "${pid0[$s]:-}" || "$t1" == 0 ]]; then cpu_line+="$s ?  "; continue; fi
    cpu_line+=$(awk -v a="${t0[$s]}" -v b="$t1" -v hz="$CLK_TCK" -v sec="$SECONDS_TO_MEASURE" -v n="$s" \
      'BEGIN {printf "%s %.1f%%  ", n, 100 * (b - a) / hz / sec}')
  done
  wait "$launcher"
  kill "$monitor" 2>/dev/null; wait "$monitor" 2>/dev/null

  local lat; lat=$(grep -h "event=command_latency" "$logs/exo_can_io.log" | tail -1)
  if [[ -z "$lat" ]]; then
    echo "$transport: no command_latency line from exo_can_io (the loop did not run); launch said:"
    tail -15 "$logs/launch.out"; return 1
  fi
  local p50 p99 p999 max count
  p50=$(sed -n 's/.*p50_us=\([0-9.]*\).*/\1/p' <<<"$lat")
  p99=$(sed -n 's/.*p99_us=\([0-9.]*\).*/\1/p' <<<"$lat")
  p999=$(sed -n 's/.*p999_us=\([0-9.]*\).*/\1/p' <<<"$lat")
  max=$(sed -n 's/.*max_us=\([0-9.]*\).*/\1/p' <<<"$lat")
  count=$(sed -n 's/.*count=\([0-9]*\).*/\1/p' <<<"$lat")
  P50[$transport]=$p50; P99[$transport]=$p99
  echo "$transport end-to-end (SYNC stamp -> JointCommand in exo_can_io): count $count p50 $p50 us p99 $p99 us p99.9 $p999 us max $max us"
  echo "$transport CPU over the window: $cpu_line"
  # The last ServiceStatus of each service: deadline misses and the loop's own counters.
  python3 - "$logs/monitor.jsonl" <<'EOF'
import json, sys
last = {}
for line in open(sys.argv[1]):
    try:
        s = json.loads(line)
    except ValueError:
        continue
    last[s.get("service", "?")] = s
for name in sorted(last):
    s = last[name]
    c = s.get("counters", {})
    keep = {k: c[k] for k in ("late_commands", "missed_commands", "trajectory_late", "hold_cycles",
                               "unmatched_frames", "desired_published", "commands_published")
            if k in c}
    print(f"  {name}: deadline_misses {s.get('deadline_misses')} seq_gaps {s.get('seq_gaps')} "
          f"{' '.join(f'{k} {v}' for k, v in keep.items())}")
EOF
  grep -h "launch: .* exited" "$logs/launch.out" | tr '\n' ' '; echo
}

for t in $TRANSPORTS; do run_transport "$t" || exit 1; done

echo "== in-process (function calls, no DDS), $SECONDS_TO_MEASURE simulated s"
inproc=$("$BUILD/bench/bench_loop_inprocess" --seconds "$SECONDS_TO_MEASURE")
echo "$inproc" | head -1
ip50=$(sed -n 's/.*inprocess_p50_us=\([0-9.]*\).*/\1/p' <<<"$inproc")
ip99=$(sed -n 's/.*inprocess_p99_us=\([0-9.]*\).*/\1/p' <<<"$inproc")
echo "== ratios"
for t in $TRANSPORTS; do
  awk -v t="$t" -v a="${P50[$t]}" -v b="${P99[$t]}" -v c="$ip50" -v d="$ip99" \
    'BEGIN {printf "%s / in-process: p50 %.0fx, p99 %.0fx\n", t, a / c, b / d}'
done
if [[ -n "${P50[shm]:-}" && -n "${P50[udp]:-}" ]]; then
  awk -v a="${P50[udp]}" -v b="${P50[shm]}" -v c="${P99[udp]}" -v d="${P99[shm]}" \
    'BEGIN {printf "udp / shm: p50 %.2fx, p99 %.2fx\n", a / b, c / d}'
fi
