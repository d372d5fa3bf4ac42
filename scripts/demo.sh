#!/usr/bin/env bash
# The main job: builds panoptes (installing the Debian packages first) and runs
# `panoptes demo` on the built-in default scenario under a virtual X display for the plots.
# Usage: scripts/demo.sh [--out DIR] [--quick] [other panoptes demo options]
set -euo pipefail
cd "$(dirname "$0")/.."
./.ci/install-deps.sh
export CCACHE_DIR="${CCACHE_DIR:-$PWD/.ccache}"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build build -j "$(nproc)" --target panoptes
exec xvfb-run -a ./build/validation/panoptes demo "$@"
