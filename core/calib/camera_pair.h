// Extrinsics of two cameras that see the board together (issue 8, `calibrate pair`; the
// paper's T31 and T32 through the auxiliary camera, docs/method.md 1 step 3): both intrinsics held
// fixed, the board poses and the relative pose solved jointly over every corner of both views
// (Ceres, SE(3)), with the covariance of the relative pose.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/calib/intrinsics.h"
#include "core/camera/brown_conrady.h"
#include "core/estimation/pose_covariance.h"
#include "core/estimation/projection_uncertainty.h"
#include "core/geometry/pose.h"

namespace panoptes::calib {

// One board pose seen by both cameras: the same object points, each camera's detections.
struct PairView {
  CalibrationView a, b;
};

struct CameraPairOptions {
  // The cameras' intrinsics covariance (9x9, [fx fy cx cy k1 k2 p1 p2 k3], from their
  // calibration; zero rows / columns for parameters held fixed). Given, the intrinsics are
  // estimated jointly with the poses under Gaussian priors of these covariances, so T_a_b's
  // covariance carries their uncertainty; absent, they are taken as exact and the covariance
  // holds the corner noise alone (too small where the intrinsics are uncertain).
  std::optional<estimation::IntrinsicsCovariance> intrinsics_covariance_a, intrinsics_covariance_b;
};

struct CameraPairSummary {
  geometry::Pose T_a_b = geometry::Pose::Identity();  // p_a = T_a_b p_b
  // Covariance of T_a_b as [rotation vector w (rad; R_a_b <- exp(w) R_a_b), translation (m)],
  // marginal over the board poses, scaled by the residual variance.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  bool covariance_ok = false;
  std::string covariance_message;
  Eigen::Vector3d rot_std_deg = Eigen::Vector3d::Zero(), t_std_m = Eigen::Vector3d::Zero();
  // What the covariance includes: "corners" (intrinsics exact) or "corners+intrinsics" (the
  // intrinsics estimated jointly under their calibration's priors).
  std::string uncertainty_sources = "corners";
  // The intrinsics after the joint solve (= the inputs when no covariance was given).
  camera::CameraModel camera_a, camera_b;
  double rms_px = 0;                 // over both cameras' corners
  std::vector<double> view_rms_px;   // per pair
  int pairs_used = 0;
  // Views left out because their own relative pose disagrees with the others': their indices in
  // the input, and "<a> / <b>: why" for each.
  std::vector<size_t> rejected_index;
  std::vector<std::string> views_rejected;
};

// Throws InputError("camera pair") for fewer than 2 pairs, mismatched points, or a view whose
// board pose cannot be initialised; NumericalError when the solve fails.
CameraPairSummary CalibrateCameraPair(const camera::CameraModel& camera_a, const camera::CameraModel& camera_b,
                                      const std::vector<PairView>& pairs, const CameraPairOptions& options = {});

}  // namespace panoptes::calib
