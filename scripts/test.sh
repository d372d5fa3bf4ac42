#!/usr/bin/env bash
# Builds panoptes and runs every test (unit, then e2e; the demo test renders plots under
# xvfb-run), then the rig-side build without the simulator (-DPANOPTES_WITH_SIM=OFF: no Embree,
# tinygltf or VTK) and its tests, then the sanitizer build (AddressSanitizer +
# UndefinedBehaviorSanitizer: the unit label and `panoptes demo --quick --no-plots --budget-trials 1`).
# Installs the Debian packages first.
# Usage: scripts/test.sh [unit|e2e|rig|asan]
set -euo pipefail
cd "$(dirname "$0")/.."
./.ci/install-deps.sh
# One compiler cache for every checkout of the project on this machine (paths relative to the
# checkout and the build folder left out of the hash, so a fresh clone elsewhere hits it too).
export CCACHE_DIR="${CCACHE_DIR:-$HOME/.cache/ccache}" CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1 \
       CCACHE_MAXSIZE="${CCACHE_MAXSIZE:-8G}"
labels=${1:-}
if [ -z "$labels" ] || [ "$labels" = unit ] || [ "$labels" = e2e ]; then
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
if [ -z "$labels" ] || [ "$labels" = asan ]; then
  # -O1 with line tables: readable reports at a bearable speed. Every finding is fatal.
  cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" \
        -DPANOPTES_SANITIZE=address,undefined -DPANOPTES_BUILD_BENCHMARKS=OFF
  cmake --build build-asan -j "$(nproc)" --target panoptes core_tests rosbag_tests hw_tests scenes_tests sim_tests validation_tests
  export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
  export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
  export LSAN_OPTIONS="suppressions=$PWD/.ci/lsan.supp:print_suppressions=0"
  # The Monte Carlo consistency tests repeat the single-trial code paths 40-120 times to test
  # statistics, not memory: left to the release run (each runs ~30x slower sanitized).
  GTEST_FILTER='-*ReportedStd*:*StdMatchesTheSpread*:*ErrorSpreadMatches*' \
    ctest --test-dir build-asan -L unit --output-on-failure -j "$(nproc)"
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
  # The demo without its plots: they render through Mesa under Xvfb, whose JIT-compiled shaders
  # leave leaks LeakSanitizer cannot attribute; the plot code runs sanitized in plots_under_xvfb.
  # One error-budget replicate: the budget repeats the pano stage's code paths.
  build-asan/validation/panoptes demo --quick --no-plots --no-images --budget-trials 1 --out "$out/demo"
  echo "sanitizer demo: passed"
fi
