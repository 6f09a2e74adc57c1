#!/usr/bin/env bash
# Starts the exo services of one host, waits until each reports active, and stops them all
# cleanly on Ctrl-C or when one of them dies (saying which).
#
#   deploy/launch.sh [--bin DIR] [--config-dir DIR] [--seconds N] [--log-dir DIR]
#                    [--services "exo_sim exo_can_io ..."]   (default: all six, in this order)
#
# The real-time chain, in start order: exo_sim, exo_can_io, exo_gait_phase, exo_trajectory,
# exo_impedance, then exo_learner. A service whose executable is not built yet is reported as
# such and skipped; the launcher then runs what exists.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
BIN="$ROOT/build/bin"
CONFIG_DIR="${EXO_CONFIG_DIR:-$ROOT/deploy/config}"
SECONDS_TO_RUN="${EXO_RUN_SECONDS:-0}"
ONLY=()
LOG_DIR="${EXO_LOG_DIR:-/tmp/exo_logs}"
while (($#)); do
  case "$1" in
    --bin) BIN=$2; shift 2 ;;
    --config-dir) CONFIG_DIR=$2; shift 2 ;;
    --seconds) SECONDS_TO_RUN=$2; shift 2 ;;
    --log-dir) LOG_DIR=$2; shift 2 ;;
    --services) read -r -a ONLY <<<"$2"; shift 2 ;;
    -h|--help) sed -n '2,12p' "$0"; exit 0 ;;
    *) echo "launch.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done

SERVICES=(exo_sim exo_can_io exo_gait_phase exo_trajectory exo_impedance exo_learner)
if ((${#ONLY[@]})); then
  for s in "${ONLY[@]}"; do
    [[ " ${SERVICES[*]} " == *" $s "* ]] || { echo "launch.sh: unknown service $s" >&2; exit 2; }
  done
  SERVICES=("${ONLY[@]}")
fi
mkdir -p "$LOG_DIR"
fastdds shm clean >/dev/null 2>&1 || true

declare -A PIDS=()
missing=()
stop_all() {
  local why=$1
  [[ -n "${FOLLOW_PID:-}" ]] && kill "$FOLLOW_PID" 2>/dev/null
  echo "launch: stopping ($why)"
  # Reverse start order: the controller goes before the drives' I/O, which goes last but one,
  # so exo_can_io sees its command stream end and puts the drives in their safe state.
  for ((i=${#SERVICES[@]}-1; i>=0; i--)); do
    local s=${SERVICES[$i]}
    [[ -n "${PIDS[$s]:-}" ]] && kill -TERM "${PIDS[$s]}" 2>/dev/null
  done
  for s in "${!PIDS[@]}"; do
    local pid=${PIDS[$s]}
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    if kill -0 "$pid" 2>/dev/null; then
      echo "launch: $s did not stop in 5 s, killing it"; kill -KILL "$pid" 2>/dev/null
    fi
    wait "$pid" 2>/dev/null; echo "launch: $s exited with $?"
  done
}
trap 'stop_all "signal"; exit 0' INT TERM

for s in "${SERVICES[@]}"; do
  exe="$BIN/$s"
  if [[ ! -x "$exe" ]]; then missing+=("$s"); continue; fi
  cfg="$CONFIG_DIR/${s#exo_}.yaml"
  args=()
  [[ -f "$cfg" ]] && args=(--config "$cfg")
  "$exe" "${args[@]}" >"$LOG_DIR/$s.out" 2>"$LOG_DIR/$s.log" &
  PIDS[$s]=$!
  # Active means: the skeleton logged event=active.
  for _ in $(seq 100); do
    grep -q "event=active" "$LOG_DIR/$s.log" 2>/dev/null && break
    kill -0 "${PIDS[$s]}" 2>/dev/null || break
    sleep 0.1
  done
  if ! kill -0 "${PIDS[$s]}" 2>/dev/null; then
    echo "launch: $s failed to start:"; tail -5 "$LOG_DIR/$s.log"
    unset "PIDS[$s]"; stop_all "$s failed"; exit 1
  fi
  echo "launch: $s active (pid ${PIDS[$s]}, log $LOG_DIR/$s.log)"
done

if ((${#missing[@]})); then
  echo "launch: not built yet: ${missing[*]}"
fi
if ((${#PIDS[@]} == 0)); then
  echo "launch: no exo service is built yet; nothing to run."
  echo "launch: what exists today: the foundation (IDL types, DDS layer, service skeleton);"
  echo "launch: run deploy/test.sh to build and test it, build/bench/bench_dds_latency for figures."
  exit 0
fi

# The learner's progress (one line per update: cost, sigma, exploration) on this terminal.
FOLLOW_PID=""
if [[ -n "${PIDS[exo_learner]:-}" ]]; then
  echo "launch: learning online; progress (also in $LOG_DIR/exo_learner.log):"
  # $! is tail's pid: killing it ends grep and sed with it (EOF on their pipe).
  tail -n +1 -F "$LOG_DIR/exo_learner.log" 2>/dev/null \
    > >(grep --line-buffered "event=update " | sed -u 's/.* event=update /  learner: /') &
  FOLLOW_PID=$!
fi

start=$(date +%s)
while true; do
  for s in "${!PIDS[@]}"; do
    if ! kill -0 "${PIDS[$s]}" 2>/dev/null; then
      wait "${PIDS[$s]}"; code=$?
      echo "launch: $s died (exit code $code); last log lines:"; tail -5 "$LOG_DIR/$s.log"
      unset "PIDS[$s]"; stop_all "$s died"; exit 1
    fi
  done
  if ((SECONDS_TO_RUN > 0)) && (( $(date +%s) - start >= SECONDS_TO_RUN )); then
    stop_all "ran ${SECONDS_TO_RUN} s"; exit 0
  fi
  sleep 0.5
done
