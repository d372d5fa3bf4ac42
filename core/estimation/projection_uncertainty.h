// Per-pixel projection uncertainty of a calibrated camera, as mrcal computes it: the covariance
// of the intrinsics propagated to the projection of an observed direction. For each pixel u of
// a grid over the frame, the direction v = Unproject(u) is held fixed in the camera frame and
//   Var(q) = J Sigma J^T,  J = d Project(params, v) / d params  (2 x 9),
// its worst-direction standard deviation sqrt(lambda_max(Var(q))) is reported. Held in the
// camera frame, this is the uncertainty of exactly what the whole-model error
// |Project_est(Unproject_true(u)) - u| measures. (mrcal also re-aligns the camera frame through
// the board poses, which removes the part of the principal-point error a rotation absorbs; the
// rig calibration, where the frames are estimated, is where that belongs.)
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/camera/brown_conrady.h"
#include "core/geometry/pose.h"

namespace panoptes::estimation {

using IntrinsicsCovariance = Eigen::Matrix<double, camera::BrownConrady::kNumParams, camera::BrownConrady::kNumParams>;

struct ProjectionUncertaintyOptions {
  int cols = 65, rows = 52;  // grid over the frame, corners included
  // kCamera: directions fixed in the camera frame. kRotationAligned: the part of the error a
  // rotation of the camera frame absorbs (fitted by least squares over the grid, as
  // RotationAlignedModelError does) is removed, as mrcal's frame re-alignment does: what a rig
  // whose extrinsic rotations are calibrated with these intrinsics still sees.
  enum class Frame { kCamera, kRotationAligned };
  Frame frame = Frame::kCamera;
  bool IsValid(std::string* why) const;
};

struct ProjectionUncertainty {
  int cols = 0, rows = 0;
  std::vector<Eigen::Vector2d> at;  // grid pixels, row-major
  std::vector<double> std_px;       // worst-direction std at each; NaN outside the model's domain
  double max_px = 0, rms_px = 0;    // over the valid grid points
  int invalid = 0;                  // grid points whose ray the model cannot unproject
};

ProjectionUncertainty ComputeProjectionUncertainty(const camera::CameraModel& model, const IntrinsicsCovariance& cov,
                                                   const ProjectionUncertaintyOptions& options);

// Worst-direction std (pixels), camera frame, of the projection of the camera-frame direction
// `ray`; NaN when the ray is outside the model's domain.
double ProjectionStdPx(const camera::CameraModel& model, const IntrinsicsCovariance& cov, const Eigen::Vector3d& ray);

// mrcal's uncertainty with the board poses: the observed point — at `range_m` along the ray of
// each grid pixel (infinity: a direction) — is held fixed in the reference frame the boards
// define, and re-expressed in the camera after a perturbation of the intrinsics and of every
// board pose through the mean over the boards (mrcal's "mean frames"):
//   dq = J_intr d_intr + J_p (1/N) sum_i (w_i x (p - t_i) + tau_i),
// p the camera-frame point, t_i board i's translation T_cam_board_i, (w_i, tau_i) its
// perturbation (rotation vector on the left, translation). `joint_cov` is over
// [9 intrinsics, then 6 per board (w_i, tau_i)], as IntrinsicsSummary::joint_covariance holds it.
// At infinity the translations drop out and the rotations count through the direction alone.
ProjectionUncertainty ComputeProjectionUncertaintyWithPoses(const camera::CameraModel& model,
                                                            const Eigen::MatrixXd& joint_cov,
                                                            const std::vector<geometry::Pose>& T_cam_board,
                                                            double range_m, const ProjectionUncertaintyOptions& options);

// The rotation R (angle-axis, radians) that best aligns `est` to `truth` over a cols x rows grid
// of the frame, min sum |Project_est(R Unproject_true(u)) - u|^2, and the residual field
// Project_est(R Unproject_true(u)) - u at each grid pixel (NaN where a model fails; counted in
// `failures`). The model error that survives a calibrated camera rotation.
struct AlignedModelError {
  Eigen::Vector3d rotation = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> at, error_px;
  int failures = 0;
  double max_px = 0, rms_px = 0;
};
AlignedModelError RotationAlignedModelError(const camera::CameraModel& truth, const camera::CameraModel& est, int cols,
                                            int rows);

}  // namespace panoptes::estimation
