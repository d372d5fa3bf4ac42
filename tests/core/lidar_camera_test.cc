// Lidar-to-camera calibration from board planes (issue 8): synthetic boards at 3-6 m tilted
// about both axes, lidar points with range noise along their rays (VLP-16 class, 1.5 cm), the
// camera's board planes perturbed by a board pose covariance; the pose recovered, its std
// against the Monte Carlo spread (+-25 %), degenerate layouts refused, RANSAC against outliers.
#include "core/calib/lidar_camera.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::calib {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

geometry::Pose Truth() {
  geometry::Pose T = geometry::Pose::Identity();
  Eigen::Matrix3d R_cam_lidar;  // lidar x right, y forward, z up; camera x right, y down, z forward
  R_cam_lidar << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  T.linear() = R_cam_lidar * Eigen::AngleAxisd(0.9 * kDeg, Eigen::Vector3d(0.4, -0.3, 0.8).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.01, -0.16, -0.02);
  return T;
}

std::vector<LidarPlaneView> Views(int count, double max_tilt_deg, std::mt19937_64& g, bool noise = true) {
  std::normal_distribution<double> N(0, 1);
  std::uniform_real_distribution<double> U(-1, 1);
  const geometry::Pose T_cam_lidar = Truth(), T_lidar_cam = T_cam_lidar.inverse();
  estimation::Matrix6d C = estimation::Matrix6d::Zero();
  C.diagonal() << std::pow(0.02 * kDeg, 2), std::pow(0.02 * kDeg, 2), std::pow(0.01 * kDeg, 2), 2.5e-7, 2.5e-7, 1e-6;
  const Eigen::Matrix<double, 6, 6> Lc = C.llt().matrixL();
  std::vector<LidarPlaneView> out;
  for (int v = 0; v < count; ++v) {
    estimation::PoseEstimate board;
    board.T.linear() = (Eigen::AngleAxisd(max_tilt_deg * kDeg * U(g), Eigen::Vector3d::UnitX()) *
                        Eigen::AngleAxisd(max_tilt_deg * kDeg * U(g), Eigen::Vector3d::UnitY())).toRotationMatrix();
    board.T.translation() = Eigen::Vector3d(0.3 * U(g), 0.2 * U(g), 4.5 + 1.5 * U(g));
    board.covariance = C;
    board.covariance_ok = true;
    LidarPlaneView view;
    view.name = "view" + std::to_string(v);
    // Points on the board (1.5 x 1.0 m about its origin), seen from the lidar.
    for (int i = 0; i < 400; ++i) {
      const Eigen::Vector3d p_cam = board.T * Eigen::Vector3d(0.75 * U(g), 0.5 * U(g), 0);
      const Eigen::Vector3d p_l = T_lidar_cam * p_cam;
      const Eigen::Vector3d n_l = T_lidar_cam.linear() * board.T.linear().col(2);
      const double r = p_l.norm(), cos_inc = std::abs(n_l.dot(p_l / r));
      const double sigma_n = 0.015 * (1 + r / 100);  // the range noise along the normal
      view.points_lidar.push_back(p_l * (1 + (noise ? sigma_n / cos_inc * N(g) : 0) / r));
      view.point_sigma_m.push_back(sigma_n);
    }
    // The camera's estimate of the plane: the board pose perturbed by its covariance.
    estimation::PoseEstimate est = board;
    if (noise) {
      Vector6d z;
      for (int i = 0; i < 6; ++i) z[i] = N(g);
      const Vector6d d = Lc * z;
      est.T.linear() = Eigen::AngleAxisd(d.head<3>().norm(), d.head<3>().normalized()).toRotationMatrix() * board.T.linear();
      est.T.translation() += d.tail<3>();
    }
    view.normal_cam = est.T.linear().col(2);
    view.offset_m = view.normal_cam.dot(est.T.translation());
    view.plane_covariance = PlaneCovariance(est);
    out.push_back(view);
  }
  return out;
}

TEST(LidarCamera, ExactDataGiveTheTruth) {
  std::mt19937_64 g(1);
  const auto c = CalibrateLidarCamera(Views(8, 35, g, false));
  const auto e = estimation::PoseError(c.T_cam_lidar.T, Truth());
  EXPECT_LT(e.head<3>().norm(), 1e-8);
  EXPECT_LT(e.tail<3>().norm(), 1e-8);
}

TEST(LidarCamera, ReportedStdMatchesTheSpread) {
  constexpr int kTrials = 100;
  Vector6d sq = Vector6d::Zero(), sd = Vector6d::Zero();
  for (int t = 0; t < kTrials; ++t) {
    std::mt19937_64 g(100 + t);
    const auto c = CalibrateLidarCamera(Views(10, 35, g));
    ASSERT_TRUE(c.T_cam_lidar.covariance_ok) << c.covariance_message;
    sq += estimation::PoseError(c.T_cam_lidar.T, Truth()).cwiseAbs2();
    sd += c.T_cam_lidar.covariance.diagonal().cwiseSqrt();
  }
  for (int i = 0; i < 6; ++i) {
    const double ratio = std::sqrt(sq[i] / kTrials) / (sd[i] / kTrials);
    EXPECT_GT(ratio, 0.75) << "component " << i;
    EXPECT_LT(ratio, 1.25) << "component " << i;
  }
}

TEST(LidarCamera, ParallelPlanesAreRefused) {
  std::mt19937_64 g(2);
  try {
    CalibrateLidarCamera(Views(10, 0.5, g));
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("do not span three directions"), std::string::npos) << e.what();
  }
}

TEST(LidarCamera, DominantPlaneDropsOutliers) {
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 300; ++i) pts.emplace_back(U(g), 5 + 0.005 * U(g), U(g));  // the plane y = 5
  for (int i = 0; i < 100; ++i) pts.emplace_back(3 * U(g), 6 + 3 * std::abs(U(g)), 3 * U(g));  // clutter, >= 1 m away
  const auto in = DominantPlanePoints(pts, 0.05, 100);
  EXPECT_EQ(in.size(), 300u);
  for (const auto& p : in) EXPECT_NEAR(p.y(), 5, 0.006);
}

}  // namespace
}  // namespace panoptes::calib
