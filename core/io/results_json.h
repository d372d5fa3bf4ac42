// JSON of the core pipelines' results: one writer per result, used by the CLI and the demo alike
// (docs/formats.md lists the keys). Numbers that could not be estimated are null, never 0.
#pragma once

#include <nlohmann/json.hpp>

#include "core/calib/chessboard.h"
#include "core/calib/intrinsics.h"
#include "core/calib/rig_calibration.h"

namespace panoptes::io {

// rms_px, fx fy cx cy dist, std {fx fy cx cy dist}, covariance (9x9, parameter order
// [fx fy cx cy k1 k2 p1 p2 k3]), projection_std_px_max / _rms (worst-direction projection std
// over the frame, null without a covariance; *_aligned_*: after the camera rotation a rig
// calibration absorbs), views_used / _rejected, coverage, k3_fixed,
// warnings.
nlohmann::json ToJson(const calib::IntrinsicsSummary& s);

// What detection dropped (docs/formats.md): dropped_corners [{view, corner [col, row],
// residual_px}] (mislocated in that view), board_defects [{corner [col, row], views_flagged,
// median_residual_px}] (mislocated in many views: left out of every view), warnings, failures.
nlohmann::json ToJson(const calib::BoardDetections& d, int cols);

// A pose estimate: T (16 numbers row-major, p_a = T p_b, metres), rot_deg and t_m (its
// rotation angle and translation), std {rot_deg: [3] rotation vector, t_mm: [3]} (null without
// a covariance).
nlohmann::json ToJson(const estimation::PoseEstimate& e);

// `calibrate rig`'s result (docs/formats.md): intrinsics per calibrated camera, cameras
// {name: {via, joint, pairwise}}, refinement, accel, cam_imu, lrf_cam, lidar_cam (null when
// the dataset has no such sequence), detection_failures, warnings.
nlohmann::json ToJson(const calib::RigCalibrationSummary& s);

// An accelerometer calibration as `calibrate accel --json` or `calibrate rig --json` (its
// "accel") writes it: bias, scale, misalignment (identity when absent) and the gravity the
// scale is per. Throws InputError naming the file and the key.
struct AccelCalibrationFile {
  imu::AccelCalibration calibration;
  double gravity = 1;  // Apply() gives specific force in units where g0 = this
};
AccelCalibrationFile ReadAccelCalibrationJson(const std::string& path);

// A finite number, or null.
nlohmann::json NumberOrNull(double v);

}  // namespace panoptes::io
