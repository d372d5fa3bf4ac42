// The closed-form planar-target estimates (core/calib/planar_target.h) against ground truth:
// exact homographies and poses from exact points, Zhang's focal lengths from views of a
// distortion-free camera, the board pose through a distorted lens; degenerate input refused with
// its reason; and the property they exist for: the same answer whatever the process allocated
// before (OpenCV's LAPACK path gave one that varied from the 9th digit).
#include "core/calib/planar_target.h"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "core/calib/chessboard.h"
#include "core/common/error.h"

namespace panoptes::calib {
namespace {

geometry::Pose BoardPose(std::mt19937& g) {
  std::uniform_real_distribution<double> U(-1, 1);
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = (Eigen::AngleAxisd(0.6 * U(g), Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(0.6 * U(g), Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.3 * U(g), Eigen::Vector3d::UnitZ()))
                  .toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.5 * U(g), 0.4 * U(g), 3.0 + 0.5 * U(g)) - T.linear() * Eigen::Vector3d(0.6, 0.375, 0);
  return T;
}

CalibrationView Project(const camera::CameraModel& cam, const geometry::Pose& T, const std::vector<Eigen::Vector3d>& board) {
  CalibrationView v{"synthetic", board, {}};
  for (const auto& p : board) {
    Eigen::Vector2d uv;
    EXPECT_TRUE(cam.Project(T * p, &uv));
    v.image_points.push_back(uv);
  }
  return v;
}

const std::vector<Eigen::Vector3d> kBoard = ChessboardObjectPoints(9, 6, 0.15);

TEST(PlanarTarget, HomographyAndPoseOfExactPinholeViewsAreExact) {
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1400, 640, 512);
  std::mt19937 g(3);
  for (int k = 0; k < 5; ++k) {
    const geometry::Pose T = BoardPose(g);
    const CalibrationView v = Project(cam, T, kBoard);
    const Eigen::Matrix3d H = PlaneHomography(v.object_points, v.image_points, "test");
    for (size_t i = 0; i < kBoard.size(); ++i)
      EXPECT_LT((((H * kBoard[i].head<2>().homogeneous()).hnormalized()) - v.image_points[i]).norm(), 1e-9);
    const geometry::Pose E = InitialBoardPose(cam, v);
    EXPECT_LT((E.linear() - T.linear()).norm(), 1e-10);
    EXPECT_LT((E.translation() - T.translation()).norm(), 1e-9);
  }
}

TEST(PlanarTarget, ZhangFocalLengthsFromDistortionFreeViews) {
  // Principal point at the centre, as the initialisation assumes: the focal lengths are exact.
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1390, 639.5, 511.5);
  std::mt19937 g(5);
  std::vector<Eigen::Matrix3d> H;
  for (int k = 0; k < 6; ++k) {
    const CalibrationView v = Project(cam, BoardPose(g), kBoard);
    H.push_back(PlaneHomography(v.object_points, v.image_points, "test"));
  }
  const auto est = PinholeFromHomographies(H, 1280, 1024, false, "test");
  EXPECT_NEAR(est.fx(), 1400, 1e-6);
  EXPECT_NEAR(est.fy(), 1390, 1e-6);
  EXPECT_EQ(est.cx(), 639.5);
  // fx = fy tied (fix_aspect_ratio): exact for a camera with square pixels.
  const auto square = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1400, 639.5, 511.5);
  H.clear();
  for (int k = 0; k < 6; ++k) {
    const CalibrationView v = Project(square, BoardPose(g), kBoard);
    H.push_back(PlaneHomography(v.object_points, v.image_points, "test"));
  }
  const auto tied = PinholeFromHomographies(H, 1280, 1024, true, "test");
  EXPECT_EQ(tied.fx(), tied.fy());
  EXPECT_NEAR(tied.fx(), 1400, 1e-6);
}

TEST(PlanarTarget, BoardPoseThroughADistortedLens) {
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399, 641, 510, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  std::mt19937 g(7);
  const geometry::Pose T = BoardPose(g);
  const geometry::Pose E = InitialBoardPose(cam, Project(cam, T, kBoard));
  EXPECT_LT((E.linear() - T.linear()).norm(), 1e-8);
  EXPECT_LT((E.translation() - T.translation()).norm(), 1e-8);
  const auto refined = RefineBoardPose(cam, Project(cam, T, kBoard));
  EXPECT_LT((refined.T.translation() - T.translation()).norm(), 1e-9);
}

TEST(PlanarTarget, DegenerateInputIsRefusedWithTheReason) {
  const auto expect_refused = [](auto f, const std::string& what) {
    try {
      f();
      ADD_FAILURE() << "accepted; expected: " << what;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  std::vector<Eigen::Vector3d> line;
  std::vector<Eigen::Vector2d> img;
  for (int i = 0; i < 6; ++i) line.emplace_back(0.1 * i, 0.2 * i, 0), img.emplace_back(10.0 * i, 7.0 * i);
  expect_refused([&] { PlaneHomography(line, img, "v"); }, "collinear");
  auto off = kBoard;
  off[3].z() = 0.01;
  std::vector<Eigen::Vector2d> any(off.size(), Eigen::Vector2d(1, 2));
  expect_refused([&] { PlaneHomography(off, any, "v"); }, "off the plane z = 0");
  expect_refused([&] { PlaneHomography({}, {}, "v"); }, ">= 4");
  // Boards parallel to the image plane (a pure translation of the board) leave f undetermined.
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1400, 639.5, 511.5);
  std::vector<Eigen::Matrix3d> H;
  for (int k = 0; k < 4; ++k) {
    geometry::Pose T = geometry::Pose::Identity();
    T.translation() = Eigen::Vector3d(-0.6 + 0.1 * k, -0.4, 3.0 + 0.2 * k);
    const CalibrationView v = Project(cam, T, kBoard);
    H.push_back(PlaneHomography(v.object_points, v.image_points, "v"));
  }
  expect_refused([&] { PinholeFromHomographies(H, 1280, 1024, false, "calibration"); }, "parallel to the image plane");
}

// The reason this module exists: the same points give the same bits whatever the heap holds.
TEST(PlanarTarget, IntrinsicsDoNotDependOnWhatTheProcessAllocatedBefore) {
  const auto cam = camera::CameraModel::FromPinhole(1280, 1024, 1400, 1399, 641, 510, {-0.28, 0.11, 4e-4, -3e-4, -0.02});
  std::mt19937 g(11);
  std::normal_distribution<double> N(0, 0.1);
  std::vector<CalibrationView> views;
  for (int k = 0; k < 10; ++k) {
    auto v = Project(cam, BoardPose(g), kBoard);
    for (auto& p : v.image_points) p += Eigen::Vector2d(N(g), N(g));
    views.push_back(v);
  }
  const auto first = CalibrateIntrinsics(views, 1280, 1024, IntrinsicsOptions{});
  std::vector<std::vector<double>> junk;  // odd sizes and offsets shift every later buffer
  for (int i = 1; i < 40; ++i) junk.emplace_back(size_t(i * 7 + 3), 1.0);
  const auto second = CalibrateIntrinsics(views, 1280, 1024, IntrinsicsOptions{});
  for (int i = 0; i < camera::BrownConrady::kNumParams; ++i) EXPECT_EQ(first.camera.params[i], second.camera.params[i]) << "param " << i;
  EXPECT_EQ(first.rms_px, second.rms_px);
}

}  // namespace
}  // namespace panoptes::calib
