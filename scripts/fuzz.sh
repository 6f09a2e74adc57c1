#!/usr/bin/env bash
# libFuzzer over the CAN decoders (issue 10): builds tests/fuzz/fuzz_can_decode.cpp with clang
# (-fsanitize=fuzzer,address,undefined; tests/unit/can/CMakeLists.txt) in build-fuzz/ and runs
# it for a fixed number of executions, then prints executions, seconds, executions per second,
# libFuzzer's last coverage line and its exit status.
#
#   scripts/fuzz.sh [RUNS] [libFuzzer options...]   RUNS: executions (default 2000000)
#   FUZZ_RUNS=N scripts/fuzz.sh                      the same; the first argument wins
#
# Exit status: libFuzzer's: 0 when every execution passed; non-zero when it found a crash, an
# out-of-bounds access, undefined behaviour or a broken invariant of the target (the input is
# saved as build-fuzz/fuzz_artifacts/crash-*; re-run it with build-fuzz/bin/fuzz_can_decode
# FILE); 2 for a bad argument; the build's status when the build fails.
# Environment: FUZZ_SEED (1: the same inputs every run), FUZZ_BUILD_DIR (build-fuzz),
# EXO_BUILD_LOCK (/tmp/exo_build.lock: configure and build hold it, so builds never overlap).
# The corpus (build-fuzz/fuzz_corpus/) is kept between runs: each run starts where the last
# one stopped.
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIR=${FUZZ_BUILD_DIR:-$ROOT/build-fuzz}
LOCK=${EXO_BUILD_LOCK:-/tmp/exo_build.lock}
case "${1:-}" in -h | --help) sed -n '2,16p' "$0"; exit 0 ;; esac
RUNS=${FUZZ_RUNS:-2000000}
if [[ $# -gt 0 && "$1" != -* ]]; then
  RUNS=$1
  shift
fi
[[ "$RUNS" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: RUNS must be a number, got '$RUNS'" >&2; exit 2; }
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ is needed (apt-get install clang)" >&2; exit 2; }

locked() { if command -v flock >/dev/null; then flock "$LOCK" "$@"; else "$@"; fi; }

echo "== build $DIR (clang, target fuzz_can_decode)"
CXX=clang++ CC=clang locked cmake -S "$ROOT" -B "$DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DEXO_BUILD_BENCH=OFF >/dev/null || exit $?
locked cmake --build "$DIR" --target fuzz_can_decode || exit $?

corpus="$DIR/fuzz_corpus"
artifacts="$DIR/fuzz_artifacts"
mkdir -p "$corpus" "$artifacts"
log="$DIR/fuzz_can_decode.log"
echo "== fuzz_can_decode -runs=$RUNS -seed=${FUZZ_SEED:-1} $* (log: $log)"
start=$(date +%s.%N)
"$DIR/bin/fuzz_can_decode" -runs="$RUNS" -seed="${FUZZ_SEED:-1}" -print_final_stats=1 \
  -artifact_prefix="$artifacts/" "$@" "$corpus" >"$log" 2>&1
status=$?
end=$(date +%s.%N)

executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
seconds=$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.1f", b - a }')
rate=$(awk -v n="${executed:-0}" -v a="$start" -v b="$end" 'BEGIN { printf "%.0f", n / (b - a) }')
echo "executions:    ${executed:-?} (asked: $RUNS)"
echo "time:          $seconds s"
echo "exec/s:        $rate"
echo "coverage:      $(grep -E '^#[0-9]+' "$log" | tail -1)"
grep -E '^(stat::|Done )' "$log" | sed 's/^/               /'
if [[ $status -ne 0 ]]; then
  echo "== libFuzzer found a problem; the end of its log:"
  tail -40 "$log"
  ls -1 "$artifacts" | sed 's/^/artifact: /'
fi
echo "exit status:   $status"
exit $status
