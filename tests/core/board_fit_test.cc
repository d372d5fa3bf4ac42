// The model-based grid check of chessboard detection (FitBoardImage): strongly distorted real
// and real-like boards are accepted, a displaced corner or a swapped row is refused.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "core/calib/chessboard.h"
#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"

namespace panoptes::calib {
namespace {

const std::string kVid5 = std::string(PANOPTES_TEST_DATA_DIR) + "/opencv-vid5-points/out_camera_data.yml";
constexpr int kCols = 9, kRows = 6;

// The verdict DetectChessboard applies to a refined grid.
bool Accepted(const std::vector<Eigen::Vector2d>& corners, int width, int height, BoardFit* fit_out = nullptr) {
  const ChessboardOptions o;
  const BoardFit fit = FitBoardImage(corners, kCols, kRows, width, height);
  if (fit_out) *fit_out = fit;
  return fit.converged && fit.worst_px <= std::max(o.max_board_residual_px, o.board_residual_factor * fit.median_px);
}

// Corners OpenCV's detector found in real photographs through a strong wide-angle lens (640x480,
// k1 = -0.42, k2 = 0.51, k3 = -0.58; OpenCV's calibration tutorial): every view is accepted.
TEST(BoardFit, AcceptsRealStronglyDistortedBoards) {
  cv::FileStorage fs(kVid5, cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat pts;
  fs["Image_points"] >> pts;
  ASSERT_EQ(pts.rows, 8);
  for (int v = 0; v < pts.rows; ++v) {
    std::vector<Eigen::Vector2d> corners;
    for (int i = 0; i < pts.cols; ++i) corners.emplace_back(pts.at<cv::Vec2f>(v, i)[0], pts.at<cv::Vec2f>(v, i)[1]);
    BoardFit fit;
    EXPECT_TRUE(Accepted(corners, 640, 480, &fit)) << "view " << v << ": worst " << fit.worst_px << " median " << fit.median_px;
    // The published per-view reprojection RMS is 0.24-0.50 px: the board model fits as well.
    EXPECT_LT(fit.median_px, 0.5) << "view " << v;
  }
}

// Real-like boards: a 640x480 wide-angle camera (k1 = -0.3 and the tutorial's lens), the board
// tilted up to 55 degrees, anywhere in the frame, 0.15 px corner noise.
struct SyntheticBoard {
  std::vector<Eigen::Vector2d> corners;
  bool ok = false;
};
SyntheticBoard MakeBoard(const camera::CameraModel& cam, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> noise(0, 0.15);
  const double square = 0.05;
  for (int attempt = 0; attempt < 100; ++attempt) {
    const Eigen::Vector3d axis = Eigen::Vector3d(U(*rng), U(*rng), 0.3 * U(*rng)).normalized();
    const double tilt = 0.96 * std::abs(U(*rng));  // up to 55 degrees
    geometry::Pose T_cam_board = geometry::Pose::Identity();
    T_cam_board.linear() = Eigen::AngleAxisd(tilt, axis).toRotationMatrix();
    const Eigen::Vector3d centre(0.25 * U(*rng), 0.18 * U(*rng), 0.35 + 0.25 * std::abs(U(*rng)));
    T_cam_board.translation() = centre - T_cam_board.linear() * Eigen::Vector3d(4 * square, 2.5 * square, 0);
    SyntheticBoard b;
    b.ok = true;
    for (const auto& X : ChessboardObjectPoints(kCols, kRows, square)) {
      Eigen::Vector2d uv;
      const Eigen::Vector3d p = T_cam_board * X;
      // Inside the frame and inside the lens's monotonic domain (r < 0.9 here).
      if (!cam.Project(p, &uv) || uv.x() < 5 || uv.y() < 5 || uv.x() > cam.width - 6 || uv.y() > cam.height - 6 ||
          p.head<2>().norm() / p.z() > 0.9) {
        b.ok = false;
        break;
      }
      b.corners.push_back(uv + Eigen::Vector2d(noise(*rng), noise(*rng)));
    }
    if (b.ok) return b;
  }
  return {};
}

std::vector<camera::CameraModel> WideAngleLenses() {
  return {camera::CameraModel::FromPinhole(640, 480, 420, 420, 322, 236, {-0.3, 0.08, 0, 0, 0}),
          camera::CameraModel::FromPinhole(640, 480, 657.5, 657.5, 319.5, 239.5, {-0.418, 0.507, 0, 0, -0.578})};
}

TEST(BoardFit, AcceptsEveryRealLikeBoardAndRefusesMislocatedCorners) {
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, kCols * kRows - 1);
  std::uniform_real_distribution<double> angle(0, 2 * M_PI);
  int boards = 0;
  for (const auto& cam : WideAngleLenses()) {
    for (int trial = 0; trial < 150; ++trial) {
      const SyntheticBoard b = MakeBoard(cam, &rng);
      ASSERT_TRUE(b.ok);
      ++boards;
      BoardFit fit;
      EXPECT_TRUE(Accepted(b.corners, cam.width, cam.height, &fit)) << "trial " << trial << ": worst " << fit.worst_px;
      // One corner displaced by 2 px in any direction.
      auto moved = b.corners;
      const int i = pick(rng);
      const double a = angle(rng);
      moved[size_t(i)] += 2.0 * Eigen::Vector2d(std::cos(a), std::sin(a));
      EXPECT_FALSE(Accepted(moved, cam.width, cam.height, &fit)) << "trial " << trial << ": corner " << i << " moved, worst " << fit.worst_px;
      if (!fit.converged) continue;
      EXPECT_EQ(fit.worst_index, i) << "trial " << trial;
      // Two adjacent rows swapped (a mis-ordered detection).
      auto swapped = b.corners;
      const int r = trial % (kRows - 1);
      for (int c = 0; c < kCols; ++c) std::swap(swapped[size_t(r) * kCols + c], swapped[size_t(r + 1) * kCols + c]);
      EXPECT_FALSE(Accepted(swapped, cam.width, cam.height)) << "trial " << trial << ": rows " << r << "," << r + 1 << " swapped";
    }
  }
  EXPECT_EQ(boards, 300);
}

}  // namespace
}  // namespace panoptes::calib
