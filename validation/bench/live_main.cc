// The main() of the benchmarks of what `panoptes live` runs: its allocator setting first
// (core/common/reuse_freed_memory.h), then Google Benchmark's.
#include <benchmark/benchmark.h>

#include "core/common/reuse_freed_memory.h"

int main(int argc, char** argv) {
  panoptes::ReuseFreedMemory();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
