// Demo / validation stage "pano" (issue 9; METHOD.md 7-8): the scenario's rig above the street
// of the procedural city, every rig camera rendered from its true pose, the ROI built by core's
// renderer (core/pano/roi.h) with the rig's *estimated* calibration, and its registration error
// measured against the truth per ROI pixel: the angle, seen from the eye, between the scene
// point the ROI pixel looks at and the scene point each layer shows there (the true camera's
// ray through the pixel the layer samples, cast by Embree); between two layers, the angle
// between their points. With the lidar's points (continuous depth), the paper's sparse
// rangefinder points (its three-nearest method), and without range (10 km).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/pano/roi.h"
#include "core/rig/rig.h"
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
  // The rig's true pose: above the street at `altitude_m`, `along_m` down the flight line,
  // looking along it, pitched by `pitch_deg` (negative: down) and rolled by `roll_deg`.
  double along_m = 150, altitude_m = 12, pitch_deg = -6, roll_deg = 4;
  sim::Vlp16Model lidar;
  sim::RangefinderModel rangefinder;
  // The paper's sparse points: this many readings aimed at surfaces within the rangefinder's
  // reach, spread over the ROI.
  int rangefinder_points = 40;
  // The same readings' first N (farthest-point order: each prefix spread over the ROI) through
  // the paper's method, for the near-zone error against the number of readings.
  std::vector<int> rangefinder_sweep = {20, 80, 160};
  // Continuous depth: triangles wider than this bridge a gap (the VLP-16's rings are 2 deg apart).
  double max_edge_deg = 3;
  double near_zone_m = 100;     // METHOD.md 8: the near zone
  // The experiments beside the headline variants (with_range, lrf, no_range, true_depth): the
  // lidar through the paper's method, the rangefinder's continuous surface, the viewer offset,
  // the rangefinder sweep and the image-based registration estimate. A campaign trial skips them.
  bool experiments = true;
  // The IMU attitude the horizon is levelled with is the truth turned by this rotation (rotation
  // vector in the IMU frame, rad): the attitude filter's error, for error budgets.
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
