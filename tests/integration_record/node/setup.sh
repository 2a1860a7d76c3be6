#!/bin/sh
# Installs the npm packages of package.json into DIR (default: build/node-mcap) once; a rerun
# with everything in place does nothing. Used by the record tests (ctest fixture) and by
# deploy/install-deps.sh. Needs node and npm (Debian: nodejs npm) and the npm registry.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:-$here/../../../build/node-mcap}
mkdir -p "$dir"
if [ -f "$dir/package.json" ] && cmp -s "$here/package.json" "$dir/package.json" &&
   [ -d "$dir/node_modules/@mcap/core" ] && [ -d "$dir/node_modules/@foxglove/ros2idl-parser" ] &&
   [ -d "$dir/node_modules/@foxglove/rosmsg2-serialization" ] && [ -d "$dir/node_modules/fzstd" ] &&
   [ -d "$dir/node_modules/lz4js" ]; then
  echo "node-mcap: $dir up to date"
  exit 0
fi
cp "$here/package.json" "$dir/package.json"
cd "$dir"
npm install --no-audit --no-fund --loglevel=error
echo "node-mcap: installed into $dir"
