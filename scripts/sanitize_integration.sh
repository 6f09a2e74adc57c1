#!/usr/bin/env bash
# ASan + UBSan over the integration tests (issue 10): the services and the process tests built
# with -fsanitize=address,undefined in build-sanitize/ (the tree deploy/test.sh uses for the
# unit tests, which CI runs under the sanitizers), then every test labelled "integration".
# A sanitizer report aborts the process that has it (abort_on_error), which fails its test.
#
#   scripts/sanitize_integration.sh [ctest -R regex]     e.g. 'loop|fault'
#
# Not in CI: the build of every service with the sanitizers takes ~25 min on 2 cores, and the
# slower services (ASan: ~2x CPU) miss more 1 kHz deadlines, so the timing bounds of some
# process tests are tighter than a sanitized build can keep on this machine; which ones, and
# why, is in docs/reliability.md. The real-time audit tests are not built here (ASan replaces
# malloc itself).
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
DIR="$ROOT/build-sanitize"
JOBS=${JOBS:-$(nproc)}
case "${1:-}" in -h|--help) sed -n '2,13p' "$0"; exit 0 ;; esac
cmake -S "$ROOT" -B "$DIR" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEXO_WERROR=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DEXO_SANITIZE=ON -DEXO_BUILD_BENCH=OFF >/dev/null || exit 1
cmake --build "$DIR" -j "$JOBS" || exit 1
fastdds shm clean >/dev/null 2>&1
# new_delete_type_mismatch=0: Fast DDS 2.9 itself trips it (RTPSReader's destructor), as in
# deploy/test.sh. Leaks are not checked: killed processes are part of the tests.
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:new_delete_type_mismatch=0
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
args=(-L integration --output-on-failure --timeout 600 -j 1)
[[ -n "${1:-}" ]] && args+=(-R "$1")
(cd "$DIR" && ctest "${args[@]}")
status=$?
fastdds shm clean >/dev/null 2>&1
exit $status
