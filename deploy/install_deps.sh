#!/usr/bin/env bash
# Installs the Debian 12 packages exo needs, only those that are missing.
# Used by deploy/run.sh and deploy/test.sh; needs root (or sudo) when something is missing.
set -euo pipefail

PACKAGES=(
  cmake ninja-build g++ pkg-config
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libeigen3-dev libspdlog-dev libyaml-cpp-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  iproute2 procps gnuplot-nox python3
)
# Extras for the test command: clang (libFuzzer target), clang-format, openssl (the DDS Security
# credentials), systemd (systemd-analyze verifies the units).
if [[ "${1:-}" == "--test" ]]; then
  PACKAGES+=(clang clang-format openssl systemd)
fi

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
if [[ $(id -u) -ne 0 ]]; then
  command -v sudo >/dev/null || { echo "install_deps: missing ${missing[*]} and not root" >&2; exit 1; }
  SUDO="sudo"
fi
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y "${missing[@]}"
