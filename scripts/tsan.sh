#!/usr/bin/env bash
# ThreadSanitizer over the unit tests of the parts that hand data between threads (issue 10):
# the SPSC queue and the loop-statistics seqlock (test_rt), the real-time log ring (test_logging),
# and the virtual CAN bus (test_can: its reader and writer threads; its multi-process tests share
# a memory segment across fork(), which TSan does not follow, and run for completeness).
# Configures build-tsan/ with -DEXO_TSAN=ON (GCC), builds only those test binaries and runs
# them through ctest with TSAN_OPTIONS=halt_on_error=1 second_deadlock_stack=1: a race report
# fails its test. Left out: everything that links Fast DDS (not built with TSan), so the status
# board's tests (test_service, which also starts DDS participants) are not run here.
#
#   scripts/tsan.sh [ctest -R regex]      default: every test of the parts above
#
# Environment: TSAN_BUILD_DIR (build-tsan), EXO_BUILD_LOCK (/tmp/exo_build.lock: configure and
# build hold it, so builds never overlap), JOBS (parallel build jobs, default: nproc).
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIR=${TSAN_BUILD_DIR:-$ROOT/build-tsan}
LOCK=${EXO_BUILD_LOCK:-/tmp/exo_build.lock}
JOBS=${JOBS:-$(nproc)}
case "${1:-}" in -h | --help) sed -n '2,15p' "$0"; exit 0 ;; esac
REGEX=${1:-'^(SpscQueue|SummarySlot|LoopStats|RtLog|RateLimiter|VirtualBus|VirtualBusBitTime)\.'}

locked() { if command -v flock >/dev/null; then flock "$LOCK" "$@"; else "$@"; fi; }

# GCC, not clang: clang links TSan's operator new statically, which collides with the
# allocation counter's (tests/support/alloc_counter.cpp), and clang 14 does not compile Fast
# DDS's headers in C++20. Without -Werror: GCC 12 warns (-Wtsan) that TSan does not model
# std::atomic_thread_fence (the seqlock of common/rt/loop_stats.hpp, the virtual bus), which
# can only cost a missed race there, as their data words are atomics. -O1: TSan's usual level.
echo "== build $DIR (-fsanitize=thread)"
locked cmake -S "$ROOT" -B "$DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DEXO_TSAN=ON -DEXO_BUILD_BENCH=OFF \
  >/dev/null || exit $?
locked cmake --build "$DIR" -j "$JOBS" --target test_rt test_logging test_can || exit $?

fastdds shm clean >/dev/null 2>&1
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 ${TSAN_OPTIONS:-}"
echo "== ctest -R '$REGEX' (TSAN_OPTIONS=$TSAN_OPTIONS)"
(cd "$DIR" && ctest -R "$REGEX" --output-on-failure --timeout 300 -j 1)
status=$?
fastdds shm clean >/dev/null 2>&1
echo "exit status: $status"
exit $status
