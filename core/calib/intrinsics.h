// Intrinsic calibration of one camera from planar-target views (docs/method.md 1, step 2):
// pinhole + Brown–Conrady, initialised in closed form (Zhang; core/calib/planar_target.h), solved by our own Ceres
// problem over the templated BrownConrady::Project (board poses on SE(3), optional robust
// loss), with the full covariance of the intrinsics and the per-pixel projection uncertainty
// (core/estimation). The same residuals, manifolds and covariance serve the rig calibrations.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera/brown_conrady.h"
#include "core/estimation/projection_uncertainty.h"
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
  // A free k3 within this many of its standard deviations of 0 is not determined by the views
  // (a Wald test at ~95 %): the summary warns and recommends fix_k3.
  double k3_significance_sd = 2.0;
  // Apply that recommendation: refit with k3 = 0 when k3 is not significant (model selection).
  bool auto_fix_k3 = false;
  // Robust loss on each corner's reprojection error (Ceres), with its scale in pixels: where
  // the loss departs from least squares. kNone for Gaussian corner noise.
  enum class Loss { kNone, kHuber, kCauchy };
  Loss loss = Loss::kNone;
  double loss_scale_px = 1.0;
  // Grid on which the projection uncertainty is evaluated over the frame, and the range of the
  // observed points for the board-frame uncertainty (infinity: directions).
  estimation::ProjectionUncertaintyOptions projection;
  double projection_range_m = std::numeric_limits<double>::infinity();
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
  // Full covariance of [fx, fy, cx, cy, k1, k2, p1, p2, k3] (zero rows / columns for fixed
  // parameters), marginal over the board poses, scaled by the residual variance.
  estimation::IntrinsicsCovariance covariance = estimation::IntrinsicsCovariance::Zero();
  bool covariance_ok = false;
  std::string covariance_message;  // why the covariance failed, when it did
  // Standard deviations: the square roots of the covariance's diagonal (NaN when it failed).
  std::array<double, camera::BrownConrady::kNumParams> stddev{};
  // Worst-direction projection std over the frame (NaN grid points outside the domain), with
  // directions fixed in the camera frame, and after the rotation a rig calibration absorbs.
  estimation::ProjectionUncertainty projection, projection_aligned;
  // mrcal's: the point held in the boards' reference frame at projection_range_m, through the
  // joint covariance of the intrinsics and the board poses (ComputeProjectionUncertaintyWithPoses).
  estimation::ProjectionUncertainty projection_board_frame;
  // [9 intrinsics, then (rotation vector, translation) per used view, in the order of the used
  // views]; empty without a covariance.
  Eigen::MatrixXd joint_covariance;
  bool k3_fixed_by_selection = false;  // auto_fix_k3 refitted with k3 = 0
  int solver_iterations = 0;
  double initial_rms_px = 0;  // of the closed-form start (core/calib/planar_target.h), before the Ceres solve
  double rms_px = 0;                  // RMS reprojection error over the used views
  std::vector<double> view_rms_px;    // per input view (rejected views too: under the final model; NaN when no pose)
  std::vector<bool> view_rejected;    // per input view
  std::vector<geometry::Pose> T_cam_target;  // per input view (rejected views: refined under the final model)
  double coverage = 0;  // fraction of the coverage grid cells holding a corner, 0..1
  int views_used = 0;
  int views_rejected = 0;
  std::vector<std::string> warnings;  // weak coverage, undetermined k3, failed covariance
};

// Throws InputError (source "calibration") for degenerate input: fewer than min_views views,
// mismatched point counts, all views at one pose. A solver that does not converge throws
// NumericalError; a singular covariance is reported in the summary (covariance_ok = false).
IntrinsicsSummary CalibrateIntrinsics(const std::vector<CalibrationView>& views, int width,
                                      int height, const IntrinsicsOptions& options);

// Fraction of a cols x rows grid over a width x height frame with at least one point.
double CornerCoverage(const std::vector<std::vector<Eigen::Vector2d>>& points, int width,
                      int height, int cols, int rows);

}  // namespace panoptes::calib
