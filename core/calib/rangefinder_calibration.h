// Laser rangefinder to camera (docs/method.md 6, issue 8): the beam's origin o and unit direction d
// in the camera frame from readings on the calibration board. At each board pose the camera's
// calibration gives the board plane n . p = h (camera frame) and the rangefinder a range r
// along its beam; the hit o + r d lies on the plane:
//   n . (o + r d) - h = 0.
// Solved linearly for (o, d) as six free numbers (the initial value), then by Ceres with d on
// the unit sphere, each hit weighted by its own sigma; the covariance from the fit's residual
// variance.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace panoptes::calib {

struct BeamHit {
  std::string name;            // view id, in messages
  Eigen::Vector3d normal_cam;  // unit normal of the board plane, camera frame
  double offset_m = 0;         // h of n . p = h
  double range_m = 0;          // the rangefinder's reading
  // Standard deviation of this hit's residual (the board plane's uncertainty at the hit and the
  // range noise), metres: the fit weights by it. Only the ratios between hits matter, since
  // the covariance is scaled by the residual variance.
  double sigma_m = 1;
};

struct RangefinderCalibrationOptions {
  // Observability (checked before the solve): the ranges must span at least this fraction of
  // their mean (else the origin slides along the beam), and the plane normals must spread over
  // at least this angle (else the direction is free about the common normal).
  double min_range_span_fraction = 0.2;
  double min_normal_spread_deg = 5.0;

  bool IsValid(std::string* why) const;
};

struct RangefinderCalibration {
  Eigen::Vector3d origin_cam = Eigen::Vector3d::Zero();     // metres
  Eigen::Vector3d direction_cam = Eigen::Vector3d::UnitZ();  // unit
  // Covariance of [origin (3, m^2), direction's tangent (2, rad^2, an orthonormal basis
  // perpendicular to d)], scaled by the residual variance.
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  bool covariance_ok = false;
  std::string covariance_message;
  Eigen::Vector3d origin_std_m = Eigen::Vector3d::Zero();
  double direction_std_deg = 0;  // sqrt of the direction's tangent variance, summed (a cone's 1 sigma radius)
  double residual_rms_m = 0;
  int hits = 0;
};

// Throws InputError("rangefinder calibration") for fewer than 6 hits, non-finite or
// non-positive ranges, or hits that do not constrain the beam (every hit at one range, all
// planes parallel), naming which; NumericalError when the solve fails.
RangefinderCalibration CalibrateRangefinder(const std::vector<BeamHit>& hits, const RangefinderCalibrationOptions& options = {});

}  // namespace panoptes::calib
