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
