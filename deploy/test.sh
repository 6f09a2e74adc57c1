#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test.
#
#   1. build/            -Werror (always in CI), all tests through CTest (a failed test is run
#                        again, 3 runs at most; the ones that needed it are listed)
#   2. build-sanitize/   ASan + UBSan, the unit tests (label "unit") through CTest
#   3. clang-format check of the project's sources (when clang-format is installed)
#
# Environment: JOBS (parallel build jobs, default: nproc), EXO_SKIP_SANITIZE=1 to skip step 2
# locally. CI=true makes warnings errors (they are errors here by default too).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
JOBS=${JOBS:-$(nproc)}

"$ROOT/deploy/install_deps.sh" --test

configure() {  # dir, optimisation level, extra args...
  local dir=$1 opt=$2; shift 2
  # -g1: line tables only. Backtraces and sanitizer reports keep function names and lines, and
  # the Eigen-heavy sources compile ~35 % faster than with full -g (cmaes.cpp: 11.7 s vs 17.7 s).
  cmake -S "$ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DEXO_WERROR=ON \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="$opt -g1 -DNDEBUG" "$@" >/dev/null
}

# Shared-memory files a killed test process may have left behind.
cleanup_shm() { fastdds shm clean >/dev/null 2>&1 || true; }

echo "== build (warnings are errors)"
configure "$ROOT/build" -O2
cmake --build "$ROOT/build" -j "$JOBS"
cleanup_shm
echo "== tests"
status=0
# A failed test runs again, up to 3 times in all. The process tests run the 1 kHz loop on a
# 2-core virtual machine, and the CI machine's host sometimes takes the CPUs for milliseconds
# at a time (a clean-clone run here: the loop at 692 commands/s, exo_can_io skipping 17 % of its
# SYNCs, in one ten-minute stretch). A broken test fails all three runs; every failed run's
# output stays in the log, and the tests that passed only on a rerun are listed at the end.
set +e
(cd "$ROOT/build" && ctest --output-on-failure --timeout 300 -j 1 --repeat until-pass:3) 2>&1 |
  tee "$ROOT/build/ctest_output.log"
ctest_status=${PIPESTATUS[0]}
set -e
((ctest_status == 0)) || status=$ctest_status
# A rerun's result line has no "N/M" in front of "Test #".
reruns=$(grep -E '^ +Test +#[0-9]+: .* Passed' "$ROOT/build/ctest_output.log" |
  sed -E 's/^ +Test +#[0-9]+: ([^ ]+) .*/\1/' || true)
if [[ -n $reruns ]]; then
  echo "== passed only on a rerun (each failed run's output is above):"
  echo "$reruns" | sed 's/^/  /'
fi
cleanup_shm

if [[ "${EXO_SKIP_SANITIZE:-0}" != "1" ]]; then
  echo "== sanitizer build (ASan + UBSan), unit tests"
  # -O2 as the main build: at -O1 GCC 12 warns (-Werror) on the allocation counters' operator
  # delete replacements (mismatched-new-delete in tests/unit/sim/alloc_test.cpp), tried once.
  configure "$ROOT/build-sanitize" -O2 -DEXO_SANITIZE=ON -DEXO_BUILD_BENCH=OFF
  # Only what the unit tests need (the services and the process tests are not run here).
  cmake --build "$ROOT/build-sanitize" -j "$JOBS" --target exo_unit_tests
  # new_delete_type_mismatch=0: Fast DDS 2.9 itself (RTPSReader's destructor, not our code)
  # trips it. The kill -9 test of the policy file is left out here: under ASan its writer child
  # is too slow to finish a write between the kills; it runs in the normal build above.
  (cd "$ROOT/build-sanitize" && ASAN_OPTIONS=detect_leaks=0:abort_on_error=1:new_delete_type_mismatch=0 \
     UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
     ctest --output-on-failure --timeout 300 -L unit -j 1 \
       -E 'PolicyFileTest.SurvivesKillDuringWriting') || status=$?
  cleanup_shm
fi

if command -v clang-format >/dev/null; then
  echo "== clang-format check"
  mapfile -t files < <(git -C "$ROOT" ls-files '*.cpp' '*.hpp' 2>/dev/null || true)
  if ((${#files[@]} > 0)); then
    if ! clang-format --dry-run --Werror "${files[@]}" 2>/tmp/exo_format.log; then
      head -20 /tmp/exo_format.log
      echo "clang-format: files differ from .clang-format (run: clang-format -i <file>)"
      status=1
    else
      echo "clang-format: ${#files[@]} files clean"
    fi
  fi
fi
exit $status
