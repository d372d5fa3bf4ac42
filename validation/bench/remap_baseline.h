// The ROI benchmarks' baseline (roi_bench, live_bench): one cv::remap of a VIS camera's 1280 x
// 1024 8UC3 frame into the issue's 1024 x 768 ROI (a 40 x 30 degree view, the camera's
// undistortion) with precomputed maps: fixed-point maps from cv::convertMaps (OpenCV's fastest
// path) or float maps. Every speed figure of the ROI is a ratio against it in the same run.
#pragma once

#include <vector>

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core/camera/brown_conrady.h"
#include "core/pano/roi.h"

namespace panoptes::bench {

// The VIS camera of the benchmarks' rig: 1280 x 1024, strongly distorted.
inline const camera::CameraModel& VisCamera() {
  static const auto m = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1400, 639.5, 511.5, {-0.28, 0.11, 0, 0, -0.02});
  return m;
}

// The issue's ROI: 1024 x 768, 40 x 30 degrees.
inline pano::RoiSpec IssueRoi() {
  pano::RoiSpec roi;
  roi.width = 1024, roi.height = 768, roi.fov_w_deg = 40, roi.fov_h_deg = 30;
  return roi;
}

// A frame of uniform noise (16-bit: 14 bits, as the LWIR camera's counts).
inline cv::Mat Noise(int w, int h, int type) {
  cv::Mat m(h, w, type);
  cv::randu(m, 0, type == CV_16U ? 16383 : 255);
  return m;
}

inline void RemapBaseline(benchmark::State& state, bool fixed_maps) {
  const auto& c = VisCamera();
  const pano::RoiSpec roi = IssueRoi();
  const cv::Matx33d K(c.fx(), 0, c.cx(), 0, c.fy(), c.cy(), 0, 0, 1),
      Kroi(roi.fx(), 0, (roi.width - 1) / 2.0, 0, roi.fy(), (roi.height - 1) / 2.0, 0, 0, 1);
  const auto d = c.distortion();
  cv::Mat mx, my;
  cv::initUndistortRectifyMap(K, std::vector<double>(d.begin(), d.end()), cv::Matx33d::eye(), Kroi, cv::Size(roi.width, roi.height),
                              CV_32FC1, mx, my);
  if (fixed_maps) cv::convertMaps(cv::Mat(mx), cv::Mat(my), mx, my, CV_16SC2);
  const cv::Mat src = Noise(1280, 1024, CV_8UC3);
  cv::Mat dst;
  for (auto _ : state) {
    cv::remap(src, dst, mx, my, cv::INTER_LINEAR);
    benchmark::DoNotOptimize(dst.data);
  }
}

}  // namespace panoptes::bench
