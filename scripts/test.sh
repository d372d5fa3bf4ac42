#!/usr/bin/env bash
# Builds panoptes and runs every test (unit, then e2e; the demo test renders plots under
# xvfb-run), then the rig-side build without the simulator (-DPANOPTES_WITH_SIM=OFF: no Embree,
# tinygltf or VTK) and its tests. Installs the Debian packages first.
# Usage: scripts/test.sh [unit|e2e|rig]
set -euo pipefail
cd "$(dirname "$0")/.."
./.ci/install-deps.sh
export CCACHE_DIR="${CCACHE_DIR:-$PWD/.ccache}"
labels=${1:-}
if [ "$labels" != rig ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
  cmake --build build -j "$(nproc)"
fi
if [ -z "$labels" ] || [ "$labels" = unit ]; then
  ctest --test-dir build -L unit --output-on-failure -j "$(nproc)"
fi
if [ -z "$labels" ] || [ "$labels" = e2e ]; then
  ctest --test-dir build -L e2e --output-on-failure
fi
if [ -z "$labels" ] || [ "$labels" = rig ]; then
  cmake -S . -B build-rig -G Ninja -DCMAKE_BUILD_TYPE=Release -DPANOPTES_WITH_SIM=OFF -DPANOPTES_BUILD_BENCHMARKS=OFF
  cmake --build build-rig -j "$(nproc)"
  ctest --test-dir build-rig --output-on-failure -j "$(nproc)"
fi
