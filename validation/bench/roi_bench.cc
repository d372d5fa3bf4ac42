// The panorama ROI per frame (issue 9's benchmark): a 1024 x 768 ROI from four cameras (3 VIS
// 1280 x 1024 8UC3, 1 LWIR 640 x 512 16-bit) with 512 range points, a new attitude and line of
// sight every frame, beside the strongest baseline in the same run: one cv::remap of a
// 1024 x 768 8UC3 image with precomputed maps (fixed-point maps from cv::convertMaps, OpenCV's
// fastest path; the float-map remap too). And the depth step alone against the number of range
// points (the per-pixel cost must not grow with N: the issue's N = 512 at most 1.5 x N = 8).
//   BM_Remap*           the baseline
//   BM_RoiFrame/grid    depth + four layers + the VIS blend; grid 1 = every pixel exact,
//                       8 = LayerOptions' default (bounded against exact in tests/core/roi_test.cc)
//   BM_Sampler*         the ROI's bilinear sampler against OpenCV's remap, one core
//   BM_Depth*/N         the depth alone
#include <chrono>
#include <map>
#include <optional>
#include <string>
#include <random>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/pano/bilinear.h"
#include "core/pano/fusion.h"
#include "core/pano/roi.h"
#include "core/common/units.h"
#include "validation/bench/remap_baseline.h"

namespace {

using panoptes::pano::DepthMethod;
using panoptes::pano::RoiSpec;
using panoptes::kDeg;

RoiSpec Roi() { return panoptes::bench::IssueRoi(); }

// Range points of a street scene (H: x right, y down, z forward): the ground 12 m below the
// eye and building facades at 30-250 m, in directions spread beyond the ROI; sky returns none.
std::vector<Eigen::Vector3d> Points(int n) {
  std::mt19937 g(1);
  std::uniform_real_distribution<double> az(-0.8, 0.8), el(-0.5, 0.3);
  std::vector<Eigen::Vector3d> p;
  while (int(p.size()) < n) {
    const double a = az(g), e = el(g);
    const Eigen::Vector3d d(std::sin(a) * std::cos(e), -std::sin(e), std::cos(a) * std::cos(e));
    double t = d.y() > 0 ? 12 / d.y() : 1e9;  // the ground
    for (int k = 0; k < 8; ++k) {               // facades facing the eye, 20 m wide, 25 m high
      const double z = 30 + 30 * k, x = (k % 2 ? 1 : -1) * (10 + 7 * k);
      const double tz = z / d.z(), px = tz * d.x(), py = tz * d.y();
      if (tz > 0 && tz < t && std::abs(px - x) < 10 && py > -13 && py < 12) t = tz;
    }
    if (t < 1e8) p.push_back(t * d);
  }
  return p;
}

using panoptes::bench::Noise;
const panoptes::camera::CameraModel& Vis() { return panoptes::bench::VisCamera(); }

void BM_RemapFixedMaps(benchmark::State& state) { panoptes::bench::RemapBaseline(state, true); }
void BM_RemapFloatMaps(benchmark::State& state) { panoptes::bench::RemapBaseline(state, false); }
BENCHMARK(BM_RemapFixedMaps)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RemapFloatMaps)->Unit(benchmark::kMillisecond)->UseRealTime();

// The ROI's sampler (RemapBilinear, serial) against OpenCV's on one core, on the same float maps:
// a VIS frame (8UC3, as the baseline) and an LWIR frame (16-bit) into 1024 x 768, every map
// entry inside the frame.
void Sampler(benchmark::State& state, bool opencv) {
  const bool lwir = state.range(0) != 0;
  const int w = lwir ? 640 : 1280, h = lwir ? 512 : 1024;
  cv::Mat mu(768, 1024, CV_32F), mv(768, 1024, CV_32F);
  for (int v = 0; v < mu.rows; ++v)  // a slightly rotated, scaled view
    for (int u = 0; u < mu.cols; ++u) {
      mu.at<float>(v, u) = float(0.1 * w + 0.6 * w * (u + 0.05 * v) / 1024), mv.at<float>(v, u) = float(0.1 * h + 0.7 * h * (v - 0.04 * u) / 768 + 0.05 * h);
    }
  const cv::Mat src = Noise(w, h, lwir ? CV_16U : CV_8UC3);
  cv::Mat dst(mu.size(), src.type(), cv::Scalar::all(0));
  const int threads = cv::getNumThreads();
  cv::setNumThreads(1);
  for (auto _ : state) {
    if (opencv) cv::remap(src, dst, mu, mv, cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
    else panoptes::pano::RemapBilinear(src, mu, mv, &dst);
    benchmark::DoNotOptimize(dst.data);
  }
  cv::setNumThreads(threads);
  state.SetLabel(lwir ? "16UC1" : "8UC3");
}
void BM_SamplerOpenCV(benchmark::State& state) { Sampler(state, true); }
void BM_SamplerRoi(benchmark::State& state) { Sampler(state, false); }
BENCHMARK(BM_SamplerOpenCV)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SamplerRoi)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// The four cameras of the ROI frame: 3 VIS 1280 x 1024 8UC3 40 deg apart, 1 LWIR 640 x 512 16-bit.
std::vector<panoptes::pano::RoiSource> Sources() {
  const auto lwir = panoptes::camera::CameraModel::FromPinhole(640, 512, 780, 780, 319.5, 255.5, {-0.22, 0.09, 0, 0, -0.01});
  std::vector<panoptes::pano::RoiSource> sources;
  for (int i = -1; i <= 1; ++i) {
    panoptes::geometry::Pose T = panoptes::geometry::Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.7 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    T.translation() = Eigen::Vector3d(0.08 * i, 0, 0);
    sources.push_back({"vis" + std::to_string(i + 1), Vis(), T, Noise(1280, 1024, CV_8UC3)});
  }
  panoptes::geometry::Pose T_lwir = panoptes::geometry::Pose::Identity();
  T_lwir.translation() = Eigen::Vector3d(0, 0.08, 0);
  sources.push_back({"lwir", lwir, T_lwir, Noise(640, 512, CV_16U)});
  return sources;
}

// A new attitude (the horizon) and line of sight every frame.
struct Motion {
  Eigen::Matrix3d Next(RoiSpec* roi) {
    roi->look_az_deg = 20 * U(g), roi->look_el_deg = 5 * U(g);
    return (Eigen::AngleAxisd(5 * kDeg * U(g), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(3 * kDeg * U(g), Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }
  std::mt19937 g{3};
  std::uniform_real_distribution<double> U{-1, 1};
};

// Each step's milliseconds per frame, as the benchmark's counters.
class Steps {
 public:
  template <class F>
  void Time(const char* step, F&& f) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    ms_[step] += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  void Report(benchmark::State& state) const {
    for (const auto& [step, ms] : ms_) state.counters[step + std::string("_ms")] = ms / double(state.iterations());
  }

 private:
  std::map<std::string, double> ms_;
};

// The frame a live view renders (RoiPipeline with keep_layers off): the depth, the frame's
// geometry (every camera's rays and the grid's smooth cells, once for all four), the VIS blend
// straight from the three VIS frames (maps and sampling fused into the blend), the LWIR layer
// (its frame sampled and where it is valid: what the fusion reads). The counters: each step's milliseconds per frame.
void BM_RoiFrame(benchmark::State& state) {
  RoiSpec roi = Roi();
  panoptes::pano::LayerOptions lo;
  lo.grid = int(state.range(0));
  const auto all = Sources();
  const std::vector<panoptes::pano::RoiSource> vis(all.begin(), all.begin() + 3), lwir(all.begin() + 3, all.end());
  const auto pts = Points(512);
  Motion motion;
  cv::Mat depth, blend, coverage;
  std::vector<panoptes::pano::RoiLayer> layers;
  Steps steps;
  for (auto _ : state) {
    const Eigen::Matrix3d R_ref_H = motion.Next(&roi);
    steps.Time("depth", [&] { panoptes::pano::RoiDepthInto(roi, pts, DepthMethod::kContinuous, panoptes::pano::kNoRangeDepthM, 180, &depth); });
    std::optional<panoptes::pano::RoiFrameGeometry> geo;
    steps.Time("geometry", [&] { geo.emplace(roi, R_ref_H, depth, all, lo); });
    steps.Time("vis_blend", [&] { panoptes::pano::BlendSourcesInto(*geo, vis, &blend, &coverage); });
    steps.Time("lwir_layer", [&] { panoptes::pano::RenderRoiLayersInto(*geo, lwir, &layers, panoptes::pano::LayerParts::kNativeAndValid); });
    benchmark::DoNotOptimize(blend.data);
  }
  steps.Report(state);
  state.SetLabel(lo.grid == 1 ? "exact" : "grid " + std::to_string(lo.grid));
}
BENCHMARK(BM_RoiFrame)->Arg(1)->Arg(8)->Unit(benchmark::kMillisecond)->UseRealTime();

// Every camera as a layer (maps, validity, weights, images: what `pano` keeps for its outputs
// and the registration estimate), then the VIS layers blended.
void BM_RoiLayers(benchmark::State& state) {
  RoiSpec roi = Roi();
  panoptes::pano::LayerOptions lo;
  const auto sources = Sources();
  const auto pts = Points(512);
  Motion motion;
  cv::Mat depth, vis;
  std::vector<panoptes::pano::RoiLayer> layers;
  Steps steps;
  for (auto _ : state) {
    const Eigen::Matrix3d R_ref_H = motion.Next(&roi);
    steps.Time("depth", [&] { panoptes::pano::RoiDepthInto(roi, pts, DepthMethod::kContinuous, panoptes::pano::kNoRangeDepthM, 180, &depth); });
    steps.Time("layers", [&] { panoptes::pano::RenderRoiLayersInto(roi, R_ref_H, depth, sources, lo, &layers); });
    steps.Time("blend", [&] { panoptes::pano::BlendLayersInto({&layers[0], &layers[1], &layers[2]}, &vis); });
    benchmark::DoNotOptimize(vis.data);
  }
  steps.Report(state);
}
BENCHMARK(BM_RoiLayers)->Unit(benchmark::kMillisecond)->UseRealTime();

// The fusion for display after the ROI frame (a live view's next step): the VIS blend and the
// LWIR layer of one frame into 8-bit BGR, thermal priority (the default) or visible only, the
// LWIR frame's noise measured on the frame as RoiPipeline does.
void BM_Fuse(benchmark::State& state) {
  RoiSpec roi = Roi();
  const auto all = Sources();
  const std::vector<panoptes::pano::RoiSource> vis(all.begin(), all.begin() + 3), lwir(all.begin() + 3, all.end());
  cv::Mat depth, blend, coverage;
  std::vector<panoptes::pano::RoiLayer> layers;
  panoptes::pano::RoiDepthInto(roi, Points(512), DepthMethod::kContinuous, panoptes::pano::kNoRangeDepthM, 180, &depth);
  panoptes::pano::BlendSourcesInto(roi, Eigen::Matrix3d::Identity(), depth, vis, {}, &blend, &coverage);
  panoptes::pano::RenderRoiLayersInto(roi, Eigen::Matrix3d::Identity(), depth, lwir, {}, &layers);
  const auto mode = state.range(0) ? panoptes::pano::FusionMode::kThermalPriority : panoptes::pano::FusionMode::kVisible;
  for (auto _ : state) {
    panoptes::pano::FusionOptions fo;  // as the ROI path: the LWIR frame's own noise
    fo.noise_std = panoptes::pano::ImageNoiseStd(lwir[0].image);
    benchmark::DoNotOptimize(panoptes::pano::Fuse(blend, coverage, layers[0].native, layers[0].valid, mode, fo).data);
  }
  state.SetLabel(panoptes::pano::FusionModeName(mode));
}
BENCHMARK(BM_Fuse)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DepthNoRange(benchmark::State& state) {  // the fill: every method's floor
  const auto roi = Roi();
  for (auto _ : state) benchmark::DoNotOptimize(panoptes::pano::RoiDepth(roi, {}, DepthMethod::kContinuous));
}
BENCHMARK(BM_DepthNoRange)->Unit(benchmark::kMillisecond)->UseRealTime();

void Depth(benchmark::State& state, DepthMethod method) {
  const auto roi = Roi();
  const auto pts = Points(int(state.range(0)));
  cv::Mat depth;
  for (auto _ : state) {
    panoptes::pano::RoiDepthInto(roi, pts, method, panoptes::pano::kNoRangeDepthM, 180, &depth);
    benchmark::DoNotOptimize(depth.data);
  }
  // The share of the ROI the points' surface covers (the rest keeps the fallback): the time
  // per covered pixel is what must not grow with N.
  state.counters["covered"] = double(cv::countNonZero(depth != panoptes::pano::kNoRangeDepthM)) / double(depth.total());
}
void BM_DepthContinuous(benchmark::State& state) { Depth(state, DepthMethod::kContinuous); }
void BM_DepthPaper(benchmark::State& state) { Depth(state, DepthMethod::kPaper); }
BENCHMARK(BM_DepthContinuous)->Arg(8)->Arg(64)->Arg(512)->Arg(4096)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DepthPaper)->Arg(8)->Arg(512)->Arg(4096)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
