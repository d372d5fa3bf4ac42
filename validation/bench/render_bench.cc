// Render throughput of a 1280x1024 VIS view of the heated target at the default quality, beside
// a bare Embree primary-ray loop at 4 rays per pixel (rtcIntersect1 and rtcIntersect16, pinhole
// rays, no shading) on the same scene and resolution. Compare frame times within one run: ratio = bare time / full
// time, against both bare loops (issue 10's goal: >= 0.7 against BM_BareEmbreeIntersect16).
#include <benchmark/benchmark.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "scenes/target_generator.h"
#include "sim/embree_scene.h"
#include "sim/renderer.h"
#include "sim/sensor_model.h"
#include "sim/target_poses.h"
#include "validation/scenario.h"

namespace {
using namespace panoptes;

struct Fixture {
  validation::Scenario scenario = validation::DefaultScenario(validation::DefaultScenesDir());
  sim::EmbreeScene scene{scenes::MakeChessboardTarget(scenario.target)};
  const validation::SimCamera& cam = scenario.cameras[0];
  geometry::Pose T_world_cam = sim::PlanTargetPoses(cam.truth, scenario.target, scenario.poses)[0].inverse();
};

Fixture& Get() {
  static Fixture f;
  return f;
}

constexpr int kSpp = 4;

// World-frame unit direction of sample s (2 x 2 grid) of pixel (x, y) through a pinhole with the
// camera's focal length and principal point: the bare loops' ray generator.
struct PinholeRays {
  Eigen::Matrix3f R;
  Eigen::Vector3f origin;
  float f, cx, cy;
  explicit PinholeRays(const Fixture& fx)
      : R(fx.T_world_cam.linear().cast<float>()),
        origin(fx.T_world_cam.translation().cast<float>()),
        f(float(fx.cam.truth.fx())),
        cx(float(fx.cam.truth.cx())),
        cy(float(fx.cam.truth.cy())) {}
  Eigen::Vector3f Dir(int x, int y, int s) const {
    return (R * Eigen::Vector3f((x + 0.25f + 0.5f * (s & 1) - 0.5f - cx) / f, (y + 0.25f + 0.5f * (s >> 1) - 0.5f - cy) / f, 1.0f))
        .normalized();
  }
};

// Renders the fixture view with the default options but `refine_spp` refinement samples; with
// the sensor model when `sensor` (the full renderer), else the radiance image alone. Counts
// primary rays into items_per_second.
void RenderLoop(benchmark::State& state, int refine_spp, bool sensor) {
  auto& f = Get();
  sim::RenderOptions ro;
  ro.adaptive_spp = refine_spp;
  uint64_t rays = 0;
  for (auto _ : state) {
    sim::RenderStats stats;
    const cv::Mat rad = sim::RenderRadiance(f.scene, f.cam.truth, f.T_world_cam, sim::Band::kVis, ro, &stats);
    benchmark::DoNotOptimize(sensor ? sim::ApplySensor(rad, f.cam.sensor, {1, 0, "cam0", true}).data : rad.data);
    rays += stats.primary_rays;
  }
  state.counters["items_per_second"] = benchmark::Counter(double(rays), benchmark::Counter::kIsRate);
  state.counters["rays_per_pixel"] = double(rays) / double(state.iterations()) / (f.cam.truth.width * f.cam.truth.height);
}

// Full renderer (Arg: refinement samples; 64 is the default): pixel centres, refinement where the
// 3 x 3 neighbourhood disagrees (tests/sim/renderer_test.cc holds its edges against a 256-spp
// reference), shading, then the sensor model (blur, noise, quantisation).
void BM_FullRenderer(benchmark::State& state) { RenderLoop(state, int(state.range(0)), true); }
BENCHMARK(BM_FullRenderer)->Arg(64)->Arg(16)->Unit(benchmark::kMillisecond)->UseRealTime();

// The two halves of the full renderer, for the profile: ray tracing to band radiance, and the
// sensor model applied to one radiance image.
void BM_RadianceOnly(benchmark::State& state) { RenderLoop(state, 64, false); }
BENCHMARK(BM_RadianceOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_SensorModelOnly(benchmark::State& state) {
  auto& f = Get();
  const sim::RenderOptions ro;
  const cv::Mat rad = sim::RenderRadiance(f.scene, f.cam.truth, f.T_world_cam, sim::Band::kVis, ro);
  for (auto _ : state) benchmark::DoNotOptimize(sim::ApplySensor(rad, f.cam.sensor, {1, 0, "cam0", true}).data);
}
BENCHMARK(BM_SensorModelOnly)->Unit(benchmark::kMillisecond)->UseRealTime();

// The bare loops' frame: rows shared between threads as the renderer shares them, one
// intersect context per task; trace_row(y, W, rays, scene, ctx) traces row y's W x kSpp rays.
template <class TraceRow>
void BareLoop(benchmark::State& state, TraceRow trace_row) {
  auto& f = Get();
  const int W = f.cam.truth.width, H = f.cam.truth.height;
  const PinholeRays rays(f);
  RTCScene scene = f.scene.handle();
  for (auto _ : state) {
    tbb::parallel_for(tbb::blocked_range<int>(0, H, 4), [&](const tbb::blocked_range<int>& rows) {
      RTCIntersectContext ctx;
      rtcInitIntersectContext(&ctx);
      for (int y = rows.begin(); y < rows.end(); ++y) trace_row(y, W, rays, scene, &ctx);
    });
  }
  state.counters["items_per_second"] =
      benchmark::Counter(double(state.iterations()) * W * H * kSpp, benchmark::Counter::kIsRate);
}

// Bare loop: the same number of pinhole primary rays (no distortion, no shading), one rtcIntersect1 each.
void BM_BareEmbreeIntersect1(benchmark::State& state) {
  BareLoop(state, [](int y, int W, const PinholeRays& rays, RTCScene scene, RTCIntersectContext* ctx) {
    const Eigen::Vector3f& o = rays.origin;
    for (int x = 0; x < W; ++x)
      for (int s = 0; s < kSpp; ++s) {
        const Eigen::Vector3f d = rays.Dir(x, y, s);
        RTCRayHit rh;
        rh.ray.org_x = o.x(); rh.ray.org_y = o.y(); rh.ray.org_z = o.z();
        rh.ray.dir_x = d.x(); rh.ray.dir_y = d.y(); rh.ray.dir_z = d.z();
        rh.ray.tnear = 0; rh.ray.tfar = INFINITY; rh.ray.time = 0; rh.ray.mask = ~0u; rh.ray.id = 0; rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene, ctx, &rh);
        benchmark::DoNotOptimize(rh.hit.geomID);
      }
  });
}
BENCHMARK(BM_BareEmbreeIntersect1)->Unit(benchmark::kMillisecond)->UseRealTime();

// Bare loop with 16-wide packets (4 pixels x 4 samples per packet).
void BM_BareEmbreeIntersect16(benchmark::State& state) {
  BareLoop(state, [](int y, int W, const PinholeRays& rays, RTCScene scene, RTCIntersectContext* ctx) {
    const Eigen::Vector3f& o = rays.origin;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (int x0 = 0; x0 < W; x0 += 4) {
      for (int k = 0; k < 16; ++k) {
        const int x = x0 + k / 4, s = k % 4;
        valid[k] = x < W ? -1 : 0;
        const Eigen::Vector3f d = rays.Dir(x, y, s);
        rh.ray.org_x[k] = o.x(); rh.ray.org_y[k] = o.y(); rh.ray.org_z[k] = o.z();
        rh.ray.dir_x[k] = d.x(); rh.ray.dir_y[k] = d.y(); rh.ray.dir_z[k] = d.z();
        rh.ray.tnear[k] = 0; rh.ray.tfar[k] = INFINITY; rh.ray.time[k] = 0; rh.ray.mask[k] = ~0u;
        rh.ray.id[k] = 0; rh.ray.flags[k] = 0;
        rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect16(valid, scene, ctx, &rh);
      benchmark::DoNotOptimize(rh.hit.geomID[0]);
    }
  });
}
BENCHMARK(BM_BareEmbreeIntersect16)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
