// The gyro pipeline of a turntable recording (docs/method.md 3, eq. 3), in one place for the CLI and
// the demo: the bias and noise at rest, the rotation segments (detected, or given), the scale
// factors with their standard deviations.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/imu/gyro_attitude.h"
#include "core/imu/record_checks.h"

namespace panoptes::imu {

struct TurntableOptions {
  double turn_angle_rad = 1.5707963267948966;  // each turn, one way and back
  double init_s = 2.0;      // seconds at rest at the start: the bias and the noise level
  // Rotation detection threshold in the record's unit; 0: threshold_noise_factor x the rest noise.
  double threshold = 0;
  double threshold_noise_factor = 10;
  double margin_s = 0.5;    // added at both ends of each detected turn (its ramps)

  bool IsValid(std::string* why) const;
};

struct TurntableSummary {
  RestStatistics rest;                    // rest.mean is the bias
  std::vector<RotationSegment> segments;
  bool segments_detected = true;
  double threshold = 0;                   // the detection threshold used (when detected)
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // measured per true rate
  Eigen::Vector3d scale_std = Eigen::Vector3d::Zero();
};

// `given_segments` non-null: use them instead of detecting. Throws InputError("recording" /
// "calibration") on a bad record or segments that do not hold a + and a - turn per axis.
TurntableSummary CalibrateGyroTurntable(const std::vector<double>& t_s, const std::vector<Eigen::Vector3d>& gyro,
                                        const TurntableOptions& options,
                                        const std::vector<RotationSegment>* given_segments = nullptr);

}  // namespace panoptes::imu
