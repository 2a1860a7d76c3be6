#!/usr/bin/env bash
# Installs the Debian 12 packages dozer needs to build, test and run its demo.
# Idempotent and non-interactive: installs only what is missing, runs `apt-get update` once,
# and only when it has something to install. Needs root (or sudo) only in that case.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git ccache
  # clang 14 (presets clang and fuzz): compiler, libFuzzer + sanitizer runtimes, symbolizer
  clang clang-14 libclang-rt-14-dev llvm-14
  # libraries
  libfastrtps-dev libfastcdr-dev fastddsgen libeigen3-dev libpcl-dev liboctomap-dev libgdal-dev
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev libgeographiclib-dev libzstd-dev liblz4-dev
  libtinyxml2-dev
  libgtest-dev libgmock-dev libbenchmark-dev libsystemd-dev nlohmann-json3-dev dpkg-dev
  # integration tests, deployment checks, reports
  iproute2 nftables systemd procps gnuplot-nox python3
  # the CAN log checked by an independent reader (tests/integration_sim/candump_test.py)
  python3-can python3-canmatrix
  # DDS Security provisioning (deploy/security/dozer-security-setup) and its tests
  openssl
  # the interop test's Cyclone DDS peers (tests/interop): libddsc, its CMake config and idlc
  cyclonedds-dev cyclonedds-tools
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

# node and npm for the record tests' independent MCAP reader (tests/integration_record/node; the
# npm packages themselves are installed into the build tree by its setup.sh when the test runs).
# Any node that is there will do (NodeSource's nodejs package carries its own npm).
if ! command -v node >/dev/null || ! command -v npm >/dev/null; then
  missing+=(nodejs npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

echo "install-deps: installing ${missing[*]}"
sudo=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then sudo=(sudo -n); else
    echo "install-deps: missing packages (${missing[*]}) and not root; run as root" >&2
    exit 1
  fi
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -q
"${sudo[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
