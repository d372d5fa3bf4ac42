// Lidar to camera extrinsics from the calibration board (docs/method.md 6; Pandey et al. 2010,
// Unnikrishnan & Hebert 2005): at each board pose the camera gives the board plane (n, h) with
// its covariance, the lidar the points on it; T_cam_lidar puts every point on its plane:
//   n . (R p + t) - h = 0.
// Closed-form start (rotation from the plane normals, Wahba; translation from the offsets),
// then Ceres over every point with each view's plane as a parameter under the camera's
// uncertainty (a Gaussian prior), so the camera's plane error enters the covariance.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/estimation/pose_covariance.h"

namespace panoptes::calib {

struct LidarPlaneView {
  std::string name;
  Eigen::Vector3d normal_cam = Eigen::Vector3d::UnitZ();  // board plane n . p = h, camera frame
  double offset_m = 0;
  Eigen::Matrix3d plane_covariance = Eigen::Matrix3d::Identity() * 1e-8;  // of [n's tangent (2, rad), h (m)]; PlaneCovariance
  std::vector<Eigen::Vector3d> points_lidar;  // the board's points, lidar frame
  std::vector<double> point_sigma_m;          // each point's range noise along the plane normal (or empty: all 1 cm)
};

// The covariance of the plane (z = 0 of the board) of a board pose T_cam_target with covariance
// `cov` ([w, tau]), over [b1 . dn, b2 . dn, dh] with (b1, b2) = PlaneTangentBasis(n).
Eigen::Matrix3d PlaneCovariance(const estimation::PoseEstimate& T_cam_target);
// An orthonormal pair perpendicular to the unit vector n.
std::pair<Eigen::Vector3d, Eigen::Vector3d> PlaneTangentBasis(const Eigen::Vector3d& n);

struct LidarCameraOptions {
  // Observability: the board normals must spread over this angle about every axis (the smallest
  // singular value of the stacked normals, as an angle); else some rotation or translation is
  // not determined.
  double min_normal_spread_deg = 5;
  bool IsValid(std::string* why) const;
};

struct LidarCameraCalibration {
  estimation::PoseEstimate T_cam_lidar;
  std::string covariance_message;
  double residual_rms_m = 0;  // point-to-plane, over every point
  int views = 0, points = 0;
};

// Throws InputError("lidar calibration") for fewer than 3 views, a view with fewer than 10
// points, or normals that do not span three directions (all planes parallel, or about one
// axis), naming which; NumericalError when the solve fails.
LidarCameraCalibration CalibrateLidarCamera(const std::vector<LidarPlaneView>& views, const LidarCameraOptions& options = {});

// The points of the dominant plane of a cloud (RANSAC, then a least-squares refit): inliers
// within `threshold_m`. Deterministic (seeded). Empty when no plane holds min_inliers.
std::vector<Eigen::Vector3d> DominantPlanePoints(const std::vector<Eigen::Vector3d>& points, double threshold_m,
                                                 size_t min_inliers, uint64_t seed = 1);

}  // namespace panoptes::calib
