// Intrinsic calibration of one camera from planar-target views (METHOD.md 1, step 2):
// pinhole + Brown–Conrady, Zhang initialisation and Levenberg–Marquardt refinement
// (cv::calibrateCamera), with parameter standard deviations from the covariance of the estimate.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"

namespace panoptes::calib {

// One view of a planar target: corresponding points, target frame (metres) and pixels.
struct CalibrationView {
  std::string name;  // image file or view id, used in messages
  std::vector<Eigen::Vector3d> object_points;
  std::vector<Eigen::Vector2d> image_points;
};

struct IntrinsicsOptions {
  bool fix_aspect_ratio = false;     // estimate fx only, fy = fx * (initial fy/fx = 1)
  bool fix_principal_point = false;  // keep (cx, cy) at the image centre ((w-1)/2, (h-1)/2)
  bool zero_tangential = false;      // p1 = p2 = 0
  bool fix_k3 = false;               // k3 = 0 (narrow-field lenses)
  // A view whose RMS reprojection error exceeds this multiple of the median view RMS is flagged
  // as an outlier and the calibration is repeated without it. <= 0 disables rejection.
  double outlier_view_factor = 3.0;
  // Fewer usable views than this is degenerate input (Zhang's method needs >= 3 planes).
  int min_views = 3;
  // Grid over the frame on which coverage is counted (cells holding at least one corner).
  int coverage_cols = 8;
  int coverage_rows = 6;

  bool IsValid(std::string* why) const;
};

struct IntrinsicsSummary {
  camera::CameraModel camera;
  // Standard deviations of [fx, fy, cx, cy, k1, k2, p1, p2, k3] (0 for fixed parameters).
  std::array<double, camera::BrownConrady::kNumParams> stddev{};
  double rms_px = 0;                  // RMS reprojection error over the used views
  std::vector<double> view_rms_px;    // per input view (rejected views too)
  std::vector<bool> view_rejected;    // per input view
  std::vector<geometry::Pose> T_cam_target;  // per input view (identity for rejected views)
  double coverage = 0;  // fraction of the coverage grid cells holding a corner, 0..1
  int views_used = 0;
  int views_rejected = 0;
  std::string message;  // warnings (e.g. weak coverage), empty when none
};

// Throws InputError (source "calibration") for degenerate input: fewer than min_views views,
// mismatched point counts, all views at one pose, or a solver that does not converge.
IntrinsicsSummary CalibrateIntrinsics(const std::vector<CalibrationView>& views, int width,
                                      int height, const IntrinsicsOptions& options);

// Fraction of a cols x rows grid over a width x height frame with at least one point.
double CornerCoverage(const std::vector<std::vector<Eigen::Vector2d>>& points, int width,
                      int height, int cols, int rows);

}  // namespace panoptes::calib
