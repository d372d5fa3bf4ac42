// Every calibration of a rig from one dataset (core/io/dataset.h), as `panoptes calibrate rig`
// runs it on a recording and the demo on a simulated one (docs/method.md 1, 2, 5, 6):
//  1. each camera's intrinsics from the intrinsics sequences;
//  2. the extrinsics sequences' board views, grouped across cameras by timestamp; each camera
//     paired with the reference directly where they share views, else through the auxiliary
//     camera at a placement that shares views with both (T_1_2 = T_3_1^-1 T_3_2, with the
//     propagated covariance); then one joint refinement of every pose and every camera's
//     intrinsics over every view, the intrinsics views included;
//  3. the accelerometer (the accel sequence), then the camera-IMU rotation from the known
//     target attitudes of the camera_imu sequence (eq. 5-9: paper, sign-aligned, optimal);
//  4. the rangefinder and the lidar to the reference camera from board planes.
// The rig frame is the reference camera's. Whatever a dataset lacks (no lidar sequence, ...) is
// left out of the result and said in `warnings`; what it has but cannot support is an error.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/calib/cam_imu_rotation.h"
#include "core/calib/intrinsics.h"
#include "core/calib/lidar_camera.h"
#include "core/calib/rangefinder_calibration.h"
#include "core/calib/rig_extrinsics.h"
#include "core/imu/accel_calibration.h"
#include "core/io/dataset.h"
#include "core/rig/rig.h"

namespace panoptes::calib {

struct KnownIntrinsics {
  camera::CameraModel camera;
  // Its covariance (IntrinsicsSummary::covariance): propagated into the pairwise extrinsics.
  std::optional<estimation::IntrinsicsCovariance> covariance;
  std::vector<CalibrationView> views;  // the views it was calibrated from (the joint refinement's)
};

struct RigCalibrationOptions {
  // Frames of different cameras (or a camera and a range sensor) at most this far apart show
  // the same board pose.
  int64_t sync_tolerance_ns = 5'000'000;
  IntrinsicsOptions intrinsics;
  // Refine every camera's intrinsics with the poses (mrcal's joint calibration).
  bool refine_intrinsics = true;
  // Cameras calibrated beforehand (the demo's intrinsics stage): the dataset's intrinsics
  // sequence is not used for them.
  std::map<std::string, KnownIntrinsics> known_intrinsics;
  int min_shared_views = 3;        // a camera pair needs this many board views in common
  double plane_inlier_m = 0.1;     // lidar: RANSAC threshold of the board's plane
  uint64_t seed = 1;               // RANSAC
  // Progress: (done, total, what).
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

struct RigCameraEstimate {
  std::string name, via;  // via: "direct" or the auxiliary placement it was chained through
  PoseEstimate pairwise, joint;  // T_rig_cam before and after the joint refinement
};

struct RigCalibrationSummary {
  std::map<std::string, IntrinsicsSummary> intrinsics;  // calibrated here (not the known ones)
  std::vector<RigCameraEstimate> cameras;                // every rig camera but the reference
  RigRefinementResult refinement;
  std::optional<imu::AccelCalibration> accel;
  double accel_gravity = 0;  // the gravity the accelerometer's scale is per (the dataset's, m/s^2)
  std::optional<CamImuRotationSummary> cam_imu;
  std::optional<RangefinderCalibration> rangefinder;
  int rangefinder_no_return = 0;
  std::optional<LidarCameraCalibration> lidar;
  rig::Rig rig;  // the calibrated rig
  std::vector<std::string> detection_failures, warnings;
  // The first lidar view (for a picture of the scan over the image).
  std::string lidar_example_image;
  rig::LidarScan lidar_example_scan;
};

// Throws InputError naming the file (and line) of a missing or malformed input, or the sequence
// and camera where the data cannot support a calibration (a camera tied to the reference by no
// views); NumericalError when a solve fails.
RigCalibrationSummary CalibrateRigDataset(const io::DatasetReader& dataset, const RigCalibrationOptions& options);

}  // namespace panoptes::calib
