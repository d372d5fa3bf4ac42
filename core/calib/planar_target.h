// Estimates from views of a planar target (z = 0 in the target frame). Closed form, in Eigen
// only: the plane-to-image homography (normalised DLT), Zhang's intrinsics from several
// homographies with the principal point at the image centre (the initialisation OpenCV uses),
// the board pose from one homography; the Ceres solves start from these. And the board pose
// refined through a calibrated camera, with its covariance.
//
// Eigen, not cv::findHomography / cv::calibrateCamera / cv::solvePnP: OpenCV's LAPACK/BLAS path
// (ATLAS on Debian) sums in an order that depends on buffer addresses, so the same points gave
// results differing from the 9th digit depending on what the process had allocated before; a
// campaign's trials would then differ between runs and rank counts. These are deterministic.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/calib/intrinsics.h"
#include "core/camera/brown_conrady.h"
#include "core/estimation/pose_covariance.h"
#include "core/geometry/pose.h"

namespace panoptes::calib {

// H with image ~ H [x y 1]^T for target points (x, y, 0) and image points (pixels or normalised
// coordinates), scaled to unit Frobenius norm. Throws InputError(source) when a point is off
// the plane z = 0, there are fewer than 4 points or they are degenerate (collinear).
Eigen::Matrix3d PlaneHomography(const std::vector<Eigen::Vector3d>& target, const std::vector<Eigen::Vector2d>& image,
                                const std::string& source);

// fx, fy from the homographies of >= 2 views (Zhang's orthogonality constraints with the
// principal point at ((w-1)/2, (h-1)/2) and no skew; fx = fy when equal_focal); distortion zero.
// Throws NumericalError(source) when the views do not determine them (boards all parallel to the
// image plane, or the solution is not positive).
camera::CameraModel PinholeFromHomographies(const std::vector<Eigen::Matrix3d>& H, int width, int height, bool equal_focal,
                                            const std::string& source);

// T_cam_target from a homography in normalised image coordinates (K^-1 H): the rotation's
// first two columns are its normalised columns, made orthonormal; the board in front (z > 0).
geometry::Pose PoseFromNormalisedHomography(const Eigen::Matrix3d& H);

// T_cam_target of one view through the camera's full model: the corners undistorted to
// normalised coordinates, their homography, its pose. The starting value of every board pose.
// Throws InputError("board pose") naming the view when a corner cannot be undistorted or the
// points are degenerate.
geometry::Pose InitialBoardPose(const camera::CameraModel& camera, const CalibrationView& view);

// The same refined by Ceres over the view's corners, the intrinsics fixed, with the pose's
// covariance ([w, tau], core/estimation/pose_covariance.h) scaled by the residual variance.
estimation::PoseEstimate RefineBoardPose(const camera::CameraModel& camera, const CalibrationView& view);

}  // namespace panoptes::calib
