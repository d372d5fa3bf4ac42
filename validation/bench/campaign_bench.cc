// Campaign scaling over MPI ranks (issue 10): the same 16-trial campaign of the intrinsics (LWIR
// camera) and IMU stages on 1 and on 2 ranks, one thread per rank, wall time. The parallel
// efficiency is T(1) / (2 T(2)); each run is a fresh `mpirun -n R panoptes campaign` (the
// process and MPI start-up count, as they do for a user).
//   build/validation/bench/campaign_bench --benchmark_min_time=0 (one run per rank count)
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#ifndef PANOPTES_CLI
#error "PANOPTES_CLI (the panoptes binary) and PANOPTES_MPIEXEC must be defined"
#endif

namespace {

void BM_Campaign16(benchmark::State& state) {
  const int ranks = int(state.range(0));
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("panoptes_campaign_bench_" + std::to_string(ranks));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  {
    std::ofstream(dir / "c.yaml") << "stages: [intrinsics, imu]\ntrials: 16\nquick: true\ncameras: [cam2_lwir]\n"
                                     "parameters:\n  allan_hours: 0.25\n";
  }
  const std::string cmd = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 " + std::string(PANOPTES_MPIEXEC) + " -n " +
                          std::to_string(ranks) + " " + PANOPTES_CLI + " campaign --config " + (dir / "c.yaml").string() +
                          " --threads 1 --no-plots --out " + (dir / "out").string() + " > " + (dir / "log").string() + " 2>&1";
  for (auto _ : state) {
    std::filesystem::remove_all(dir / "out");
    if (std::system(cmd.c_str()) != 0) state.SkipWithError(("campaign failed: see " + (dir / "log").string()).c_str());
  }
  state.counters["ranks"] = ranks;
}
BENCHMARK(BM_Campaign16)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->UseRealTime()->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
