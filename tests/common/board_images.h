// Chessboard images that look like real thermal photographs (tests only): a board seen in
// perspective, drawn with area-sampled edges, then the ways a real LWIR frame departs from a
// render: optical blur of 2-4 px, low contrast, non-uniform heating across the plate, a sky or
// grass background, sensor noise, 8- or 16-bit counts with an offset, either polarity, and a
// false-colour palette. The true corner positions come with each image.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

namespace panoptes::testing {

enum class Background { kFlat, kSky, kGrass };

struct ThermalLikeOptions {
  int width = 640, height = 480;
  int cols = 9, rows = 6;          // inner corners
  double board_fraction = 0.6;     // board width (its quiet zone included) over the image width
  double tilt_deg = 25;            // board tilt about a random in-plane axis
  double blur_sigma_px = 2.5;      // optical blur (Gaussian sigma)
  double plate = 0.55, squares = 0.35;  // plate and square levels, 0..1 of full scale
  double heating_gradient = 0.0;   // plate level change across the board (fraction of full scale)
  Background background = Background::kFlat;
  double background_level = 0.2;
  double noise_sigma = 0.01;       // fraction of full scale
  bool sixteen_bit = false;        // 16-bit counts: offset 20000, 1 count per 1e-4 of full scale
  bool false_colour = false;       // 3-channel palette (inferno) instead of grey
  // Misprints: inner corner index -> displacement (pixels in the image) of the printed pattern.
  std::vector<std::pair<int, Eigen::Vector2d>> misprint;
};

struct ThermalLikeImage {
  cv::Mat image;
  std::vector<Eigen::Vector2d> corners;  // inner corners, row-major, true positions (misprints moved)
  bool in_frame = true;                  // the whole plate lies inside the image
};

// The board's image through a homography of its plane; `rng` places and tilts it.
inline ThermalLikeImage MakeThermalLikeBoard(const ThermalLikeOptions& o, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  cv::RNG cv_rng((*rng)());  // textures and noise, seeded from the caller's stream
  const int sq_cols = o.cols + 1, sq_rows = o.rows + 1;  // squares
  // Board plane in square units, centred; a pinhole camera looking at it tilted.
  const double f = 0.9 * o.width;
  const double axis_angle = M_PI * U(*rng);
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(o.tilt_deg * M_PI / 180, Eigen::Vector3d(std::cos(axis_angle), std::sin(axis_angle), 0)).toRotationMatrix() *
      Eigen::AngleAxisd(0.3 * U(*rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const double z = f * (sq_cols + 1) / (o.board_fraction * o.width);
  const Eigen::Vector3d t(0.08 * U(*rng) * sq_cols, 0.08 * U(*rng) * sq_rows, z);
  auto project = [&](double x, double y) {
    const Eigen::Vector3d p = R * Eigen::Vector3d(x - 0.5 * sq_cols, y - 0.5 * sq_rows, 0) + t;
    return Eigen::Vector2d(f * p.x() / p.z() + 0.5 * (o.width - 1), f * p.y() / p.z() + 0.5 * (o.height - 1));
  };
  ThermalLikeImage out;
  // Square vertices (sq_cols + 1) x (sq_rows + 1); inner ones may be misprinted.
  std::vector<Eigen::Vector2d> vertex;
  for (int j = 0; j <= sq_rows; ++j)
    for (int i = 0; i <= sq_cols; ++i) vertex.push_back(project(i, j));
  for (const auto& [index, d] : o.misprint) vertex[size_t((index / o.cols + 1) * (sq_cols + 1) + index % o.cols + 1)] += d;
  for (int r = 0; r < o.rows; ++r)
    for (int c = 0; c < o.cols; ++c) out.corners.push_back(vertex[size_t((r + 1) * (sq_cols + 1) + c + 1)]);

  // Levels in float at 8x supersampling, area-averaged down.
  constexpr int kSs = 8;
  cv::Mat hi(o.height * kSs, o.width * kSs, CV_32F);
  if (o.background == Background::kFlat) {
    hi.setTo(o.background_level);
  } else {
    // Sky: a cold vertical gradient; grass: warm noisy texture.
    cv::Mat tex(o.height / 8 + 1, o.width / 8 + 1, CV_32F);
    cv_rng.fill(tex, cv::RNG::NORMAL, 0, 1);
    cv::resize(tex, tex, hi.size(), 0, 0, cv::INTER_CUBIC);
    for (int v = 0; v < hi.rows; ++v) {
      float* p = hi.ptr<float>(v);
      const double y = double(v) / hi.rows;
      for (int u = 0; u < hi.cols; ++u)
        p[u] = float(o.background == Background::kSky ? o.background_level * (0.5 + 0.8 * y) + 0.01 * p[u]
                                                       : o.background_level + 0.05 * tex.at<float>(v, u));
    }
  }
  auto hi_pt = [&](const Eigen::Vector2d& p) {  // image pixel centres -> supersampled, fixed point
    return cv::Point(int(std::lround(((p.x() + 0.5) * kSs - 0.5) * 16)), int(std::lround(((p.y() + 0.5) * kSs - 0.5) * 16)));
  };
  // The plate (with the heating gradient along the board's x), then the squares.
  cv::Mat plate_mask(hi.size(), CV_8U, cv::Scalar(0));
  // The plate extends half a square beyond the squares (the quiet zone of a real target).
  const cv::Point outline[4] = {hi_pt(project(-0.5, -0.5)), hi_pt(project(sq_cols + 0.5, -0.5)), hi_pt(project(sq_cols + 0.5, sq_rows + 0.5)),
                                hi_pt(project(-0.5, sq_rows + 0.5))};
  cv::fillConvexPoly(plate_mask, outline, 4, cv::Scalar(255), cv::LINE_8, 4);
  cv::Mat squares_mask(hi.size(), CV_8U, cv::Scalar(0));
  for (int j = 0; j < sq_rows; ++j)
    for (int i = 0; i < sq_cols; ++i) {
      if ((i + j) % 2) continue;
      const size_t a = size_t(j * (sq_cols + 1) + i);
      const cv::Point q[4] = {hi_pt(vertex[a]), hi_pt(vertex[a + 1]), hi_pt(vertex[a + sq_cols + 2]), hi_pt(vertex[a + sq_cols + 1])};
      cv::fillConvexPoly(squares_mask, q, 4, cv::Scalar(255), cv::LINE_8, 4);
    }
  for (const auto& q : outline)
    if (q.x < 0 || q.y < 0 || q.x >= hi.cols * 16 || q.y >= hi.rows * 16) out.in_frame = false;
  const double u0 = outline[0].x / 16.0, u1 = outline[1].x / 16.0;
  for (int v = 0; v < hi.rows; ++v) {
    float* p = hi.ptr<float>(v);
    const uint8_t *pm = plate_mask.ptr<uint8_t>(v), *sm = squares_mask.ptr<uint8_t>(v);
    for (int u = 0; u < hi.cols; ++u) {
      if (!pm[u]) continue;
      const double across = std::clamp((u - u0) / (u1 - u0 + 1e-9), 0.0, 1.0);
      const double heat = o.heating_gradient * (across - 0.5);
      p[u] = float(sm[u] ? o.squares + 0.3 * heat : o.plate + heat);
    }
  }
  cv::Mat img;
  cv::resize(hi, img, cv::Size(o.width, o.height), 0, 0, cv::INTER_AREA);
  if (o.blur_sigma_px > 0) cv::GaussianBlur(img, img, cv::Size(), o.blur_sigma_px);
  cv::Mat noise(img.size(), CV_32F);
  cv_rng.fill(noise, cv::RNG::NORMAL, 0, o.noise_sigma);
  img += noise;
  if (o.sixteen_bit) {
    img.convertTo(out.image, CV_16U, 1e4, 20000);
  } else {
    cv::Mat g8;
    img.convertTo(g8, CV_8U, 255);
    if (o.false_colour) cv::applyColorMap(g8, out.image, cv::COLORMAP_INFERNO);
    else out.image = g8;
  }
  return out;
}

// The same, drawn again (up to 100 times) until the whole plate lies inside the image.
inline ThermalLikeImage MakeThermalLikeBoardInFrame(const ThermalLikeOptions& o, std::mt19937_64* rng) {
  ThermalLikeImage img = MakeThermalLikeBoard(o, rng);
  for (int k = 0; k < 100 && !img.in_frame; ++k) img = MakeThermalLikeBoard(o, rng);
  return img;
}

}  // namespace panoptes::testing
