// `calibrate intrinsics` on 47 real LWIR photographs (640x480, tests/data/thermal-czha626)
// against OpenCV's pipeline on the same images in the same run: findChessboardCornersSB with
// EXHAUSTIVE | ACCURACY (the image as given, else inverted) and cv::calibrateCamera. The issue's
// goal: ours within 1.5x of OpenCV's. Run:
//   build/validation/bench/calibrate_bench --benchmark_min_time=1
// and compare the two real_time figures (items_per_second: images per second).
#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <tbb/parallel_for.h>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "core/io/images.h"

namespace {

using namespace panoptes;

const std::vector<calib::NamedImage>& Images() {
  static const std::vector<calib::NamedImage> images = [] {
    std::vector<std::string> files;
    for (const auto& e : std::filesystem::directory_iterator(PANOPTES_TEST_DATA_DIR "/thermal-czha626"))
      if (e.path().extension() == ".jpg") files.push_back(e.path().string());
    std::sort(files.begin(), files.end());
    return io::LoadImages(files);
  }();
  return images;
}

constexpr int kCols = 6, kRows = 5;

// Ours: detection (parallel over images) and the Ceres calibration with its covariance.
void BM_PanoptesCalibrateIntrinsics(benchmark::State& state) {
  calib::ChessboardOptions co;
  co.cols = kCols, co.rows = kRows, co.invert = true;
  for (auto _ : state) {
    const auto det = calib::DetectBoardViews(Images(), co, 0.1);
    const auto s = calib::CalibrateIntrinsics(det.views, 640, 480, calib::IntrinsicsOptions{});
    benchmark::DoNotOptimize(s.rms_px);
    state.counters["views"] = double(det.views.size());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(Images().size()));
}

// OpenCV's: the same images, detection in parallel too (the fair baseline), then calibrateCamera.
void BM_OpenCvCalibrateCamera(benchmark::State& state) {
  std::vector<cv::Point3f> board;
  for (int r = 0; r < kRows; ++r)
    for (int c = 0; c < kCols; ++c) board.emplace_back(0.1f * c, 0.1f * r, 0.f);
  for (auto _ : state) {
    const auto& images = Images();
    std::vector<std::vector<cv::Point2f>> found(images.size());
    std::vector<char> ok(images.size(), 0);
    tbb::parallel_for(size_t(0), images.size(), [&](size_t i) {
      const cv::Mat gray = calib::ToGray8(images[i].image, false);
      const int flags = cv::CALIB_CB_EXHAUSTIVE | cv::CALIB_CB_ACCURACY;
      ok[i] = cv::findChessboardCornersSB(gray, cv::Size(kCols, kRows), found[i], flags) ||
              cv::findChessboardCornersSB(255 - gray, cv::Size(kCols, kRows), found[i], flags);
    });
    std::vector<std::vector<cv::Point2f>> pts;
    std::vector<std::vector<cv::Point3f>> obj;
    for (size_t i = 0; i < images.size(); ++i)
      if (ok[i]) pts.push_back(found[i]), obj.push_back(board);
    cv::Mat K, D;
    std::vector<cv::Mat> rv, tv;
    benchmark::DoNotOptimize(cv::calibrateCamera(obj, pts, cv::Size(640, 480), K, D, rv, tv));
    state.counters["views"] = double(pts.size());
  }
  state.SetItemsProcessed(int64_t(state.iterations()) * int64_t(Images().size()));
}

BENCHMARK(BM_OpenCvCalibrateCamera)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PanoptesCalibrateIntrinsics)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
