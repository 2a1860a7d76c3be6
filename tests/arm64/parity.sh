#!/bin/sh
# The map update's fast loop on aarch64 (the Jetson beside the lidar): cross-compiles the
# mapping core's integrator and its parity tests (IntegratorParity.*: the fast loop's NEON
# branches against the scalar reference loop, bit for bit) with Debian's aarch64 cross compiler,
# statically, and runs them under qemu-user. Not part of `make test` (the cross tool chain is a
# ~300 MB install); `make test-arm64` runs it. Usage: tests/arm64/parity.sh [OUT_DIR]
set -eu
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
OUT=${1:-"$ROOT/build-arm64"}
need=""
command -v aarch64-linux-gnu-g++ >/dev/null 2>&1 || need="$need g++-aarch64-linux-gnu"
command -v qemu-aarch64 >/dev/null 2>&1 || need="$need qemu-user"
[ -d /usr/src/googletest/googletest/src ] || need="$need googletest"
[ -d /usr/include/eigen3 ] || need="$need libeigen3-dev"
if [ -n "$need" ]; then
  if [ "$(id -u)" -ne 0 ]; then echo "parity.sh: missing:$need (install them as root)" >&2; exit 2; fi
  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q $need
fi
CXX=aarch64-linux-gnu-g++
GT=/usr/src/googletest/googletest
mkdir -p "$OUT"
cd "$ROOT"
# The same flags as the native build of the mapping core (warnings as errors; no FP contraction,
# so the fast and reference loops round alike where the target has FMA).
FLAGS="-O2 -DNDEBUG -std=c++20 -ffp-contract=off -Wall -Wextra -Wpedantic -Wshadow -Wold-style-cast -Wdouble-promotion -Werror"
INC="-Iservices/mapping/include -Iservices/mapping/core/include -Iservices/mapping/core/test -Icommon/spline/include -Icommon/machine/include -Icommon/geometry/include -isystem /usr/include/eigen3 -isystem $GT/include"
[ -f "$OUT/gtest-all.o" ] || $CXX -O1 -isystem $GT/include -I$GT -c $GT/src/gtest-all.cc -o "$OUT/gtest-all.o"
[ -f "$OUT/gtest_main.o" ] || $CXX -O1 -isystem $GT/include -c $GT/src/gtest_main.cc -o "$OUT/gtest_main.o"
objs=""
for src in services/mapping/core/src/integrator.cpp services/mapping/core/src/elevation_map.cpp \
           services/mapping/core/src/pose_history.cpp services/mapping/core/src/params.cpp \
           common/machine/src/machine.cpp common/geometry/src/rotation.cpp \
           services/mapping/core/test/integrator_parity_test.cpp; do
  o="$OUT/$(echo "$src" | tr / _).o"
  $CXX $FLAGS $INC -c "$src" -o "$o"
  objs="$objs $o"
done
$CXX -static -o "$OUT/integrator_parity_arm64" $objs "$OUT/gtest-all.o" "$OUT/gtest_main.o" -lpthread 2>&1 |
  grep -v -e getaddrinfo -e 'in function' >&2 || true
file "$OUT/integrator_parity_arm64" | grep -q aarch64
qemu-aarch64 "$OUT/integrator_parity_arm64" --gtest_brief=1
