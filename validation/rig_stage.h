// Demo / validation stage "rig" (issue 8; docs/method.md 1 step 3, 5, 6): the scenario's rig
// calibration dataset is simulated, then calibrated from the data alone with the intrinsics the
// earlier stage estimated (core/calib/rig_calibration.h):
//  - camera extrinsics: SWIR and LWIR paired directly with the reference (they share its
//    field), the side VIS cameras through the auxiliary camera (T_1_2 = T_3_1^-1 T_3_2), then
//    one joint refinement of every pose and every camera's intrinsics over all board views (the
//    intrinsics views included);
//  - camera-IMU rotation from M known target positions (eq. 5-9: paper, sign-aligned, optimal);
//  - rangefinder to reference camera from readings on the board;
//  - VLP-16 lidar to reference camera from board planes (camera pose vs lidar points);
// every estimate scored against the truth.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/calib/rig_calibration.h"
#include "sim/imu_simulator.h"
#include "validation/rig_dataset.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// What the earlier stages estimated, the inputs a real rig's calibration would have too.
struct RigStageInputs {
  // Every scenario camera's intrinsics (auxiliary included) and the board views they were
  // calibrated from: the joint refinement solves them with the rig sessions, intrinsics free
  // (mrcal's joint calibration).
  std::map<std::string, calib::KnownIntrinsics> intrinsics;
  sim::ImuModel imu_model;  // the simulated device
};

// The inputs from the intrinsics and IMU stages' results.
struct IntrinsicsStageResult;
struct ImuStageResult;
RigStageInputs RigInputsFrom(const Scenario& scenario, const IntrinsicsStageResult& intrinsics, const ImuStageResult& imu);

struct RigStageOptions {
  std::string out_dir;       // dataset/, calib/rig.yaml and plots/ below it
  bool write_images = true;  // keep the simulated dataset (out_dir/dataset) after the calibration
  bool plots = true;         // the VTK rig picture (needs a display: xvfb-run)
  RigDatasetOptions dataset;  // its dir and progress are the stage's
  std::function<void(int, int, const std::string&)> progress;

  bool IsValid(std::string* why) const;
};

struct RigCameraResult {
  std::string name, via;  // via: "direct" or the auxiliary placement
  calib::PoseEstimate pairwise, joint;  // T_rig_cam before and after the joint refinement
  geometry::Pose truth;
};

struct RigStageResult {
  calib::RigCalibrationSummary calibration;  // what `panoptes calibrate rig` reports on the dataset
  std::vector<RigCameraResult> cameras;      // with their truth
  nlohmann::json metrics;   // metrics.json "rig", "cam_imu", "lrf_cam", "lidar_cam"
  std::vector<std::string> report_lines, plot_files;
};

// Simulates the rig's calibration dataset (validation/rig_dataset.h, without the intrinsics
// sequence: those views are the inputs'), runs core's CalibrateRigDataset on it as `calibrate
// rig` does, and scores every estimate against the scenario's truth.
RigStageResult RunRigStage(const Scenario& scenario, const RigStageInputs& inputs, const RigStageOptions& options);

}  // namespace panoptes::validation
