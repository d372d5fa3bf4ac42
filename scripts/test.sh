#!/usr/bin/env bash
# Builds panoptes and runs every test (unit, then e2e; the demo test renders plots under
# xvfb-run). Installs the Debian packages first. Usage: scripts/test.sh [unit|e2e]
set -euo pipefail
cd "$(dirname "$0")/.."
./.ci/install-deps.sh
export CCACHE_DIR="${CCACHE_DIR:-$PWD/.ccache}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
labels=${1:-}
if [ -z "$labels" ] || [ "$labels" = unit ]; then
  ctest --test-dir build -L unit --output-on-failure -j "$(nproc)"
fi
if [ -z "$labels" ] || [ "$labels" = e2e ]; then
  ctest --test-dir build -L e2e --output-on-failure
fi
