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
  libfastrtps-dev libfastcdr-dev fastddsgen libeigen3-dev libpcl-dev liboctomap-dev
  libyaml-cpp-dev libspdlog-dev libfmt-dev libcli11-dev libgeographiclib-dev libzstd-dev
  libgtest-dev libgmock-dev libbenchmark-dev libsystemd-dev nlohmann-json3-dev dpkg-dev
  # integration tests, deployment checks, reports
  iproute2 nftables systemd procps gnuplot-nox python3
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed'; then
    missing+=("$p")
  fi
done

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
