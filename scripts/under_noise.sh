#!/usr/bin/env bash
# Runs a command while tests/tools/sched_noise takes both CPUs away in random SCHED_FIFO bursts:
# a quiet machine made to look like a loaded CI virtual machine (p99 latencies of ms). The
# process tests' load-sensitive bounds are checked this way (docs/reliability.md).
#
#   scripts/under_noise.sh [--burst-ms MIN:MAX] [--gap-ms MIN:MAX] -- COMMAND...
#
# Example: scripts/under_noise.sh -- ctest --test-dir build -R LoopProcesses --output-on-failure
# Defaults: --burst-ms 1:6 --gap-ms 5:25 (about 15 % of each CPU). Needs root (SCHED_FIFO) and
# build/bin/sched_noise (ninja -C build sched_noise). Exit code: the command's.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
NOISE=${NOISE_BIN:-$ROOT/build/bin/sched_noise}
args=(--burst-ms 1:6 --gap-ms 5:25)
while (($# > 0)) && [[ $1 != -- ]]; do
  case $1 in
    --burst-ms | --gap-ms) args+=("$1" "${2:?$1 wants MIN:MAX}"); shift 2 ;;
    -h | --help) sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) echo "under_noise.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
  esac
done
[[ ${1:-} == -- ]] && shift
(($# > 0)) || { echo "under_noise.sh: no command after --" >&2; exit 2; }
[[ -x $NOISE ]] || { echo "under_noise.sh: $NOISE missing (ninja -C build sched_noise)" >&2; exit 2; }
"$NOISE" "${args[@]}" &
noise=$!
trap 'kill -INT $noise 2>/dev/null || true; wait $noise 2>/dev/null || true' EXIT
"$@"
