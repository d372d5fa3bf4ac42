// Overlapping ADEV at all octave taus of a 3-hour 1 kHz record (10.8 M samples) beside a single
// memory pass over the same array (a sum) in the same executable. The goal: OADEV costs at most
// 1.5 x (number of taus) single passes. Compare the two Time columns of one run.
#include <random>

#include <benchmark/benchmark.h>

#include "core/imu/allan.h"

namespace {

const std::vector<double>& Record() {
  static const std::vector<double> y = [] {
    std::vector<double> v(10'800'000);
    std::mt19937_64 g(1);
    std::normal_distribution<double> n(0, 0.1);
    for (auto& s : v) s = n(g);
    return v;
  }();
  return y;
}

void BM_SinglePassSum(benchmark::State& state) {
  const auto& y = Record();
  for (auto _ : state) {
    double s = 0;
    for (double v : y) s += v;
    benchmark::DoNotOptimize(s);
  }
  state.counters["items_per_second"] = benchmark::Counter(double(state.iterations()) * y.size(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SinglePassSum)->Unit(benchmark::kMillisecond);

void BM_OadevOctaveTaus(benchmark::State& state) {
  const auto& y = Record();
  panoptes::imu::AllanOptions o;
  o.tau0_s = 1e-3;
  size_t taus = 0;
  for (auto _ : state) {
    const auto r = panoptes::imu::ComputeAllan(y, o);
    taus = r.tau_s.size();
    benchmark::DoNotOptimize(r.dev.data());
  }
  state.counters["taus"] = double(taus);
  state.counters["items_per_second"] = benchmark::Counter(double(state.iterations()) * y.size(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_OadevOctaveTaus)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
