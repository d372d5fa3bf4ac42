// Demo / validation stage "pano" (issues 9, 20; docs/method.md 7-8) in three steps:
//   1 (sim)        the flight's data: validation::FlightSource flies the scenario's rig over the
//                  street of the procedural city (the IMU from its rest, every camera triggered,
//                  each lidar firing from its own pose); and a still view for the experiments a
//                  stream cannot give (readings aimed over the ROI, each pixel's true depth);
//   2 (core)       the one ROI path a real rig runs (pano::RoiPipeline: the attitude filter's
//                  horizon, the *estimated* rig, depth from the revolution, layers, fusion), one
//                  pipeline per variant; the still view through the same renderer with the true
//                  attitude (turned by attitude_error_rad: the error budget's diagnostic);
//   3 (validation) the registration error against the truth (validation/pano_scoring.h).
// Variants: the lidar's points (continuous depth and the paper's three-nearest method), without
// range (10 km), the viewer offset (eq. 12 and eq. 11) on the flight; the paper's sparse
// rangefinder points, the true depth and the readings sweep on the still view.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/imu/accel_calibration.h"
#include "core/pano/roi.h"
#include "core/rig/rig.h"
#include "sim/imu_simulator.h"
#include "sim/lidar.h"
#include "sim/rangefinder.h"
#include "validation/scenario.h"

namespace panoptes::validation {

// Rendered camera frames by (scenario seed, camera, true pose): runs of the stage that differ only
// in the calibration they are given (an error budget's) render each frame once.
using PanoFrameCache = std::map<std::string, cv::Mat>;

struct PanoStageOptions {
  std::string out_dir;  // images/pano/ and plots/ below it
  bool write_images = true;
  // VTK heat maps of the registration error in out_dir/plots/ (need an X display: validation/plots.h).
  bool plots = false;
  std::string city_gltf;  // empty: scenes/city/default_city.glb of the scenes directory
  // 1024 x 768 at 40 x 30 deg (the paper's), looking 22 deg right: across the seam of the
  // reference and the right VIS camera, over the SWIR and LWIR fields.
  pano::RoiSpec roi = [] {
    pano::RoiSpec r;
    r.look_az_deg = 22;
    return r;
  }();
  // The headline variants on the simulated flight through the one ROI path (the filter's
  // attitude); false: every variant from the still pose with the true attitude (the error
  // budget's and campaigns' diagnostic, whose frames the cache keeps).
  bool flight = true;
  // The flight: `flight_ground_s` at rest (the filter's start: 1 s), take-off, the scored
  // trigger `flight_delay_s` later, `along_m` down the line at `altitude_m` (the weave's roll
  // and pitch).
  double flight_ground_s = 1.5, flight_delay_s = 0.5, flight_speed_mps = 15;
  std::optional<sim::ImuModel> imu;  // the flight's IMU (default: the mpu9150 preset of the scenario's seed)
  // Applied to the flight's accelerometer before the filter (the IMU stage's; per imu->gravity).
  std::optional<imu::AccelCalibration> accel_calibration;
  // The still view: above the street at `altitude_m`, `along_m` down the flight line, looking
  // along it, pitched by `pitch_deg` (negative: down) and rolled by `roll_deg`.
  double along_m = 150, altitude_m = 12, pitch_deg = -6, roll_deg = 4;
  sim::Vlp16Model lidar;
  sim::RangefinderModel rangefinder;
  // The paper's sparse points: this many readings aimed at surfaces within the rangefinder's
  // reach, spread over the ROI.
  int rangefinder_points = 80;
  // The same readings' first N (farthest-point order: each prefix spread over the ROI) through
  // the paper's method, for the near-zone error against the number of readings.
  std::vector<int> rangefinder_sweep = {20, 40, 160};
  // Continuous depth: triangles wider than this bridge a gap (the VLP-16's rings are 2 deg apart).
  double max_edge_deg = 3;
  double near_zone_m = 100;     // docs/method.md 8: the near zone
  // The experiments beside the headline variants (with_range, lrf, no_range, true_depth): the
  // lidar through the paper's method, the rangefinder's continuous surface, the viewer offset,
  // the rangefinder sweep and the image-based registration estimate. A campaign trial skips them.
  bool experiments = true;
  // The still view's horizon is levelled with the true IMU attitude turned by this rotation
  // (rotation vector in the IMU frame, rad): the attitude filter's error, for error budgets.
  Eigen::Vector3d attitude_error_rad = Eigen::Vector3d::Zero();
  PanoFrameCache* frame_cache = nullptr;  // optional

  bool IsValid(std::string* why) const;
};

struct PanoStageResult {
  nlohmann::json metrics;  // metrics.json "pano"
  std::vector<std::string> report_lines, image_files, plot_files;
};

// `estimated`: the calibrated rig (every camera with intrinsics and T_rig_cam, imu0, lidar0).
PanoStageResult RunPanoStage(const Scenario& scenario, const rig::Rig& estimated, const PanoStageOptions& options);

}  // namespace panoptes::validation
