#!/usr/bin/env bash
# The README's main command: installs what is missing, builds (Release), and runs the demo
# (deploy/demo.sh): the whole system on the simulated exoskeleton walking the flat profile,
# learning online for a bounded number of updates, then a summary and plots in results/demo/.
#
#   deploy/run.sh [--quick] [--updates N]     the demo (about 6 minutes; --quick about 1)
#   deploy/run.sh --forever [launch.sh options]   all six services until Ctrl-C (deploy/launch.sh)
#
# Ctrl-C stops every process cleanly. Environment: JOBS (build jobs, default nproc).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
JOBS=${JOBS:-$(nproc)}

"$ROOT/deploy/install_deps.sh"
cmake -S "$ROOT" -B "$ROOT/build-release" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DEXO_BUILD_TESTS=OFF >/dev/null
cmake --build "$ROOT/build-release" -j "$JOBS"

if [[ "${1:-}" == "--forever" ]]; then
  shift
  exec "$ROOT/deploy/launch.sh" --bin "$ROOT/build-release/bin" "$@"
fi
exec "$ROOT/deploy/demo.sh" --bin "$ROOT/build-release/bin" "$@"
