// The ROI's depth from range points (issue 9): the paper's three-nearest-points method (k-d
// tree) and the continuous Delaunay one, at 1024 x 768 for 100 to 10 000 range points; the
// per-pixel cost must not grow with the number of points. The baseline in the same run: the
// pixel rays alone (what every method pays), and the layers of three cameras (eq. 10-12).
#include <random>

#include <benchmark/benchmark.h>

#include "core/pano/roi.h"

namespace {

using panoptes::pano::DepthMethod;
using panoptes::pano::RoiSpec;

RoiSpec Roi() {
  RoiSpec roi;
  roi.width = 1024, roi.height = 768, roi.fov_w_deg = 40, roi.fov_h_deg = 30;
  return roi;
}

// Range points on a terrain-like surface ahead, spread beyond the ROI.
std::vector<Eigen::Vector3d> Points(int n) {
  std::mt19937 g(1);
  std::uniform_real_distribution<double> az(-0.6, 0.6), el(-0.45, 0.45), r(20, 400);
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < n; ++i) {
    const double a = az(g), e = el(g), d = r(g);
    p.emplace_back(d * std::sin(a) * std::cos(e), -d * std::sin(e), d * std::cos(a) * std::cos(e));
  }
  return p;
}

void BM_DepthNoRange(benchmark::State& state) {  // the rays and the fill: every method's floor
  const auto roi = Roi();
  for (auto _ : state) benchmark::DoNotOptimize(panoptes::pano::RoiDepth(roi, {}, DepthMethod::kContinuous));
  state.counters["Mpix_per_s"] = benchmark::Counter(double(state.iterations()) * roi.width * roi.height * 1e-6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DepthNoRange)->Unit(benchmark::kMillisecond);

void BM_Depth(benchmark::State& state) {
  const auto roi = Roi();
  const auto pts = Points(int(state.range(1)));
  const auto method = state.range(0) == 0 ? DepthMethod::kPaper : DepthMethod::kContinuous;
  for (auto _ : state) benchmark::DoNotOptimize(panoptes::pano::RoiDepth(roi, pts, method));
  state.SetLabel(state.range(0) == 0 ? "paper" : "continuous");
  state.counters["Mpix_per_s"] = benchmark::Counter(double(state.iterations()) * roi.width * roi.height * 1e-6, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Depth)->ArgsProduct({{0, 1}, {100, 1000, 10000}})->Unit(benchmark::kMillisecond);

void BM_Layers3Cameras(benchmark::State& state) {
  const auto roi = Roi();
  const auto cam = panoptes::camera::CameraModel::FromPinhole(1280, 1024, 1400, 1400, 639.5, 511.5, {-0.28, 0.11, 0, 0, -0.02});
  std::vector<panoptes::pano::RoiSource> sources;
  for (int i = -1; i <= 1; ++i) {
    panoptes::geometry::Pose T = panoptes::geometry::Pose::Identity();
    T.linear() = Eigen::AngleAxisd(0.87 * i, Eigen::Vector3d::UnitY()).toRotationMatrix();
    sources.push_back({"cam" + std::to_string(i + 1), cam, T, cv::Mat(1024, 1280, CV_8U, cv::Scalar(100))});
  }
  const cv::Mat depth = panoptes::pano::RoiDepth(roi, Points(1000), DepthMethod::kContinuous);
  for (auto _ : state) benchmark::DoNotOptimize(panoptes::pano::RenderRoiLayers(roi, Eigen::Matrix3d::Identity(), depth, sources));
}
BENCHMARK(BM_Layers3Cameras)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
