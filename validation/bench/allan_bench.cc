// Overlapping ADEV at all octave taus of a 3-hour 1 kHz record (10.8 M samples) beside a single
// memory pass over the same array (a sum) in the same executable. The goal: OADEV costs at most
// 1.5 x (number of taus) single passes. Compare the two Time columns of one run.
//
// Reading an EuRoC imu0/data.csv (1 M rows of 7 columns, nanosecond timestamps, 135 MB in the
// page cache) for one column beside a plain read of the same file (fread and count the lines,
// what `wc -l` does): the reader's goal is at most 7.5 x the plain read (3 s against 0.4 s for
// the 1.46 GB 3-hour file).
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <benchmark/benchmark.h>

#include "core/imu/allan.h"
#include "core/io/columns.h"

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

const std::string& EurocFile() {
  static const std::string path = [] {
    const std::string p = (std::filesystem::temp_directory_path() / "panoptes_allan_bench_imu0.csv").string();
    std::ofstream f(p);
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],"
         "a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    std::mt19937_64 g(2);
    std::normal_distribution<double> n(0, 1);
    char line[256];
    long long t = 1403636579758555392LL;
    for (int i = 0; i < 1'000'000; ++i, t += 1'000'000) {
      std::snprintf(line, sizeof line, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", t, 1e-3 * n(g), 1e-3 * n(g), 1e-3 * n(g),
                    0.01 * n(g), 0.01 * n(g), 9.81 + 0.01 * n(g));
      f << line;
    }
    return p;
  }();
  return path;
}

void BM_PlainReadCountLines(benchmark::State& state) {
  const std::string& path = EurocFile();
  std::vector<char> buf(size_t(1) << 22);
  size_t bytes = 0;
  for (auto _ : state) {
    std::FILE* f = std::fopen(path.c_str(), "rb");
    size_t lines = 0, got;
    bytes = 0;
    while ((got = std::fread(buf.data(), 1, buf.size(), f)) > 0) {
      bytes += got;
      for (const char* p = buf.data(); (p = static_cast<const char*>(std::memchr(p, '\n', size_t(buf.data() + got - p))));
           ++p)
        ++lines;
    }
    std::fclose(f);
    benchmark::DoNotOptimize(lines);
  }
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(bytes));
}
BENCHMARK(BM_PlainReadCountLines)->Unit(benchmark::kMillisecond);

void BM_ReadUniformSeriesOneColumn(benchmark::State& state) {
  const std::string& path = EurocFile();
  panoptes::io::UniformSeriesOptions o;
  o.value_column = 1;
  size_t rows = 0;
  for (auto _ : state) {
    const auto s = panoptes::io::ReadUniformSeries(path, o);
    rows = s.values.size();
    benchmark::DoNotOptimize(s.values.data());
  }
  state.counters["items_per_second"] = benchmark::Counter(double(state.iterations()) * double(rows), benchmark::Counter::kIsRate);
  state.SetBytesProcessed(int64_t(state.iterations()) * int64_t(std::filesystem::file_size(path)));
}
BENCHMARK(BM_ReadUniformSeriesOneColumn)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
