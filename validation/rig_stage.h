// Demo / validation stage "rig" (issue 8; METHOD.md 1 step 3, 5, 6): on the scenario's rig,
// with the intrinsics and the accelerometer calibration the earlier stages estimated,
//  - camera extrinsics: SWIR and LWIR paired directly with the reference (they share its
//    field), the side VIS cameras through the auxiliary camera (T_1_2 = T_3_1^-1 T_3_2), then
//    one joint refinement of every pose and every camera's intrinsics over all board views (the
//    intrinsics views included);
//  - camera-IMU rotation from M known target positions (eq. 5-9: paper, sign-aligned, optimal);
//  - rangefinder to reference camera from readings on the board;
//  - VLP-16 lidar to reference camera from board planes (camera pose vs lidar points);
// every image rendered, every board detected, every estimate scored against the truth.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/calib/cam_imu_rotation.h"
#include "core/calib/lidar_camera.h"
#include "core/calib/rangefinder_calibration.h"
#include "core/calib/rig_extrinsics.h"
#include "core/imu/accel_calibration.h"
#include "core/rig/rig.h"
#include "sim/imu_simulator.h"
#include "sim/lidar.h"
#include "sim/rangefinder.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// What the earlier stages estimated, the inputs a real rig's calibration would have too.
struct RigStageInputs {
  std::map<std::string, camera::CameraModel> intrinsics;  // every scenario camera, auxiliary included
  // The board views each camera's intrinsics were calibrated from: the joint refinement solves
  // them with the rig sessions, intrinsics free (mrcal's joint calibration).
  std::map<std::string, std::vector<calib::CalibrationView>> intrinsics_views;
  sim::ImuModel imu_model;                                // the simulated device
  imu::AccelCalibration accel;                            // its calibration (units of g0)
};

// The inputs from the intrinsics and IMU stages' results (every camera's estimate and used
// views; the IMU device and its accelerometer calibration).
struct IntrinsicsStageResult;
struct ImuStageResult;
RigStageInputs RigInputsFrom(const Scenario& scenario, const IntrinsicsStageResult& intrinsics, const ImuStageResult& imu);

struct RigStageOptions {
  std::string out_dir;       // calib/rig.yaml, images/rig/ and plots/ below it
  bool write_images = true;
  bool plots = true;           // the VTK rig picture (needs a display: xvfb-run)
  int cam_imu_positions = 10;  // M of METHOD.md 5
  double imu_hold_s = 5;       // the IMU's static record at each position
  int rangefinder_views = 30;
  sim::RangefinderModel rangefinder;
  int lidar_views = 12;
  sim::Vlp16Model lidar;
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

struct RigCameraResult {
  std::string name, via;  // via: "direct" or the auxiliary placement
  calib::PoseEstimate pairwise, joint;  // T_rig_cam before and after the joint refinement
  geometry::Pose truth;
};

struct RigStageResult {
  std::vector<RigCameraResult> cameras;
  calib::RigRefinementResult refinement;
  calib::CamImuRotationSummary cam_imu;
  calib::RangefinderCalibration rangefinder;
  calib::LidarCameraCalibration lidar;
  rig::Rig estimated;       // the calibrated rig (written to calib/rig.yaml)
  nlohmann::json metrics;   // metrics.json "rig", "cam_imu", "lrf_cam", "lidar_cam"
  std::vector<std::string> report_lines, plot_files;
};

RigStageResult RunRigStage(const Scenario& scenario, const RigStageInputs& inputs, const RigStageOptions& options);

}  // namespace panoptes::validation
