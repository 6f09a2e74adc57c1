#!/usr/bin/env bash
# The demo (the README's main command runs it after the build): the whole distributed system on
# the simulated exoskeleton walking the flat profile, learning online for a bounded number of
# updates, then a summary and plots.
#
#   deploy/demo.sh [--bin DIR] [--updates N] [--window S] [--quick] [--out DIR] [--config-dir DIR]
#
#   1. exo_sim, exo_can_io, exo_gait_phase, exo_trajectory, exo_impedance (deploy/launch.sh)
#      and exo_monitor --json (every ServiceStatus, for the summary);
#   2. "before": the start policy (imitation of the pilot's gait, K_P = 50) for S seconds;
#   3. exo_learner --fresh learns online until N updates (progress lines on this terminal);
#   4. exo_learner stops; exo_trajectory keeps the learned mean: "after", S seconds;
#   5. everything stops cleanly; scripts/demo_summary.py prints cost before/after (the mean's
#      rollout of the first and last updates), the interaction force before/after (the
#      simulator's ground truth in the two windows), deadline misses and end-to-end latency
#      (ServiceStatus), and writes OUT/demo_cost.png, OUT/demo_force.png.
# Defaults: 40 updates, 30 s windows (about 6 minutes); --quick: 6 updates, 10 s windows
# (about a minute). Ctrl-C stops everything and still summarises what was recorded.
# exo_experiment --distributed runs a scenario through this script with its own --config-dir.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$ROOT/build/bin"
CONFIG_DIR="$ROOT/deploy/config"
OUT="$ROOT/results/demo"
UPDATES=40
BASE=30
while (($#)); do
  case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --updates) UPDATES=$2; shift 2 ;;
    --quick) UPDATES=6; BASE=10; shift ;;
    --window) BASE=$2; shift 2 ;;
    --out) OUT=$2; shift 2 ;;
    --config-dir) CONFIG_DIR=$2; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "demo.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ "$UPDATES" =~ ^[1-9][0-9]*$ ]] || { echo "demo.sh: --updates must be a positive integer" >&2; exit 2; }
[[ "$BASE" =~ ^[1-9][0-9]*$ ]] || { echo "demo.sh: --window must be a positive integer (seconds)" >&2; exit 2; }
for exe in exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance exo_learner exo_monitor; do
  [[ -x "$BIN/$exe" ]] || { echo "demo.sh: $BIN/$exe is not built" >&2; exit 1; }
done
LOGS=/tmp/exo_logs
TRUTH=$(sed -n 's/^ *ground_truth_csv: *\([^ #]*\).*/\1/p' "$CONFIG_DIR/sim.yaml")
[[ -n "$TRUTH" ]] || { echo "demo.sh: $CONFIG_DIR/sim.yaml has no sim.ground_truth_csv" >&2; exit 2; }
mkdir -p "$OUT" "$LOGS"
rm -f "$TRUTH" "$OUT/marks.txt"
PROGRESS=$(sed -n 's/^ *progress_file: *\([^ #]*\).*/\1/p' "$CONFIG_DIR/learner.yaml")
mono() { python3 -c 'import time; print(time.monotonic_ns())'; }
mark() { echo "$1 $(mono)" >> "$OUT/marks.txt"; }

LAUNCH_PID="" MONITOR_PID="" LEARNER_PID="" FOLLOW_PID=""
finish() {
  [[ -n "$FOLLOW_PID" ]] && kill "$FOLLOW_PID" 2>/dev/null
  if [[ -n "$LEARNER_PID" ]] && kill -0 "$LEARNER_PID" 2>/dev/null; then
    kill -TERM "$LEARNER_PID"; wait "$LEARNER_PID" 2>/dev/null
  fi
  # TERM, not INT: a background job of a script ignores SIGINT (launch.sh traps both).
  [[ -n "$LAUNCH_PID" ]] && { kill -TERM "$LAUNCH_PID" 2>/dev/null; wait "$LAUNCH_PID" 2>/dev/null; }
  [[ -n "$MONITOR_PID" ]] && { kill -TERM "$MONITOR_PID" 2>/dev/null; wait "$MONITOR_PID" 2>/dev/null; }
  LAUNCH_PID="" MONITOR_PID="" LEARNER_PID="" FOLLOW_PID=""
}
trap 'echo "demo: interrupted"; mark interrupted; finish; summarise; exit 130' INT TERM
summarise() {
  [[ "$PROGRESS" -ef "$OUT/progress.jsonl" ]] || cp -f "$PROGRESS" "$OUT/progress.jsonl" 2>/dev/null
  python3 "$ROOT/scripts/demo_summary.py" --truth "$TRUTH" --progress "$OUT/progress.jsonl" \
    --status "$OUT/status.jsonl" --marks "$OUT/marks.txt" --out "$OUT"
}

echo "demo: starting the real-time services (logs in $LOGS)"
"$ROOT/deploy/launch.sh" --bin "$BIN" --config-dir "$CONFIG_DIR" --log-dir "$LOGS" \
  --services "exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance" > "$OUT/launch.log" 2>&1 &
LAUNCH_PID=$!
for _ in $(seq 300); do
  [[ $(grep -c " active " "$OUT/launch.log" 2>/dev/null) -ge 5 ]] && break
  kill -0 "$LAUNCH_PID" 2>/dev/null || break
  sleep 0.1
done
if [[ $(grep -c " active " "$OUT/launch.log") -lt 5 ]]; then
  echo "demo: the services did not come up:"; cat "$OUT/launch.log"; finish; exit 1
fi
sed 's/^/  /' "$OUT/launch.log"
"$BIN/exo_monitor" --json > "$OUT/status.jsonl" 2> "$LOGS/exo_monitor.log" &
MONITOR_PID=$!

echo "demo: before learning: the start policy for $BASE s"
sleep 3   # the gait estimate locks (a few steps)
mark before_start; sleep "$BASE"; mark before_end

echo "demo: learning online until $UPDATES updates (progress also in $LOGS/exo_learner.log)"
"$BIN/exo_learner" --config "$CONFIG_DIR/learner.yaml" --fresh > "$LOGS/exo_learner.out" 2> "$LOGS/exo_learner.log" &
LEARNER_PID=$!
mark learning_start
tail -n +1 -F "$LOGS/exo_learner.log" 2>/dev/null \
  > >(grep --line-buffered "event=update " | sed -u 's/.* event=update /  learner: /') &
FOLLOW_PID=$!
start=$(date +%s)
shown=0
while true; do
  if ! kill -0 "$LEARNER_PID" 2>/dev/null; then
    echo "demo: exo_learner exited; last log lines:"; tail -5 "$LOGS/exo_learner.log"; finish; exit 1
  fi
  if ! kill -0 "$LAUNCH_PID" 2>/dev/null; then
    echo "demo: a real-time service died:"; tail -5 "$OUT/launch.log"; finish; exit 1
  fi
  n=$(wc -l < "$PROGRESS" 2>/dev/null || echo 0)
  if ((n > shown)); then
    shown=$n
    el=$(( $(date +%s) - start ))
    echo "demo: progress $n/$UPDATES updates, elapsed ${el} s, remaining ~$(( el * (UPDATES - n) / n + BASE + 5 )) s"
  fi
  ((n >= UPDATES)) && break
  if (( $(date +%s) - start > 60 + 30 * UPDATES )); then
    echo "demo: only $n of $UPDATES updates after $(( $(date +%s) - start )) s; stopping"; finish; summarise; exit 1
  fi
  sleep 0.5
done
kill "$FOLLOW_PID" 2>/dev/null; FOLLOW_PID=""
kill -TERM "$LEARNER_PID"; wait "$LEARNER_PID" 2>/dev/null; LEARNER_PID=""
mark learning_end
echo "demo: after learning: the learned mean for $BASE s"
sleep 3   # both legs switch to the mean at their next heel strike
mark after_start; sleep "$BASE"; mark after_end
finish
summarise
