// What `panoptes live` renders at the camera rate (issue 20): the default rig's simulated flight
// at 30 Hz (the simulator's stream, rendered once beforehand and held in memory, as a live rig's
// drivers hand over decoded frames) through the one ROI path with `live`'s settings
// (core/pano/roi_pipeline.h: the visible blend straight from the sources, only the LWIR layer
// the fusion reads, the registration estimate due every 10th frame on its worker thread,
// thermal-priority fusion) at
// 1024 x 768, every IMU sample and lidar revolution of the stream taken in. Every frame is
// rendered (none passed over): the time per frame is what the two cores sustain.
//   BM_LiveFlight   counters: frames, fps (frames over the whole stream's processing time),
//                   the frame's render time p50 / p95 / max (ms), camera_rate_share (fps over
//                   the cameras' 30 Hz: >= 1 sustains it), estimates (the registration's,
//                   made on the worker beside the frames)
//   BM_RemapFixedMaps  the same-run baseline (validation/bench/remap_baseline.h): one cv::remap
//                   of a 1024 x 768 8UC3 image with fixed-point maps; the frame's p50 over it is
//                   roi_bench's ratio on the whole path
// Not in it: `live`'s overlay, window and video, and the drivers' receive threads (record_bench).
#include <algorithm>
#include <chrono>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/common/statistics.h"
#include "core/pano/roi_pipeline.h"
#include "validation/bench/remap_baseline.h"
#include "validation/flight_dataset.h"
#include "validation/rig_dataset.h"

namespace {

using namespace panoptes;

constexpr double kCameraRateHz = 30;

struct Flight {
  validation::Scenario scenario = validation::DefaultScenario(validation::DefaultScenesDir());
  sim::ImuModel imu = sim::ImuPreset("mpu9150", 1);
  std::vector<rig::Measurement> stream;
  double imu_rate_hz = 0, lidar_rate_hz = 0;
};

// One second of the flight's frames after the IMU's rest on the ground, rendered once.
const Flight& TheFlight() {
  static const Flight* flight = [] {
    auto* f = new Flight;
    validation::FlightDatasetOptions o;
    o.camera_rate_hz = kCameraRateHz, o.flight_s = 1;
    validation::FlightSource source(f->scenario, f->imu, o);
    while (auto m = source.Next()) f->stream.push_back(std::move(*m));
    f->imu_rate_hz = validation::ImuSensorYaml(f->scenario, f->imu).rate_hz, f->lidar_rate_hz = o.lidar.rotation_hz;
    return f;
  }();
  return *flight;
}

void BM_RemapFixedMaps(benchmark::State& state) { bench::RemapBaseline(state, true); }
BENCHMARK(BM_RemapFixedMaps)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_LiveFlight(benchmark::State& state) {
  const Flight& flight = TheFlight();
  pano::RoiPipelineOptions po;  // `live --size 1024x768 --look 22,0` (the defaults of roi_options.cc otherwise)
  po.roi.width = 1024, po.roi.height = 768, po.roi.look_az_deg = 22;
  po.keep_layers = false, po.registration_every = 10, po.registration_in_background = true;
  po.gravity_mps2 = flight.imu.gravity, po.imu_rate_hz = flight.imu_rate_hz, po.lidar_rate_hz = flight.lidar_rate_hz;
  std::vector<double> frame_ms;
  double seconds = 0, estimates = 0;
  size_t frames = 0;
  for (auto _ : state) {
    pano::RoiPipeline pipeline(flight.scenario.TruthRig(), flight.scenario.rig.reference, po);
    const auto start = std::chrono::steady_clock::now();
    for (const auto& m : flight.stream) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto out = pipeline.Feed(m);
      if (!out.empty()) frame_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / double(out.size()));
      frames += out.size();
      benchmark::DoNotOptimize(out.data());
    }
    frames += pipeline.Finish().size();
    estimates += double(pipeline.registration_estimates());
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  const double fps = double(frames) / seconds;
  state.counters["frames"] = double(frames) / double(state.iterations());
  state.counters["fps"] = fps;
  state.counters["camera_rate_share"] = fps / kCameraRateHz;
  state.counters["frame_ms_p50"] = Quantile(frame_ms, 0.5);
  state.counters["frame_ms_p95"] = Quantile(frame_ms, 0.95);
  state.counters["frame_ms_max"] = Quantile(frame_ms, 1.0);
  state.counters["estimates"] = double(estimates) / double(state.iterations());
}
BENCHMARK(BM_LiveFlight)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
