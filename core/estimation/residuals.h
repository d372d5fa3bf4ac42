// Residual functors of the calibration back-end, templated on the camera model (its static
// Project over any scalar, e.g. ceres::Jet) so one library serves every calibration: board
// corners here; relative poses, point-to-plane and beam hits join them for the rig.
#pragma once

#include <Eigen/Core>

#include "core/estimation/pose_block.h"

namespace panoptes::estimation {

// Reprojection error of one target point seen by a camera, pixels divided by sigma_px:
//   r = (Project(intrinsics, T_cam_target * X_target) - uv) / sigma_px.
// Parameter blocks: intrinsics (CameraModelT::kNumParams), T_cam_target (PoseBlock).
// `tie_fy_to_fx`: fy = aspect * fx (the intrinsics' fy entry is then unused and held constant).
template <typename CameraModelT>
struct TargetPointReprojection {
  Eigen::Vector3d X_target;
  Eigen::Vector2d uv;
  double sigma_px = 1.0;
  bool tie_fy_to_fx = false;
  double aspect = 1.0;

  template <typename T>
  bool operator()(const T* intrinsics, const T* T_cam_target, T* r) const {
    const T X[3] = {T(X_target.x()), T(X_target.y()), T(X_target.z())};
    T p_cam[3];
    TransformPoint(T_cam_target, X, p_cam);
    T params[CameraModelT::kNumParams];
    for (int i = 0; i < CameraModelT::kNumParams; ++i) params[i] = intrinsics[i];
    if (tie_fy_to_fx) params[CameraModelT::kFy] = T(aspect) * intrinsics[CameraModelT::kFx];
    T q[2];
    if (!CameraModelT::Project(params, p_cam, q)) return false;
    r[0] = (q[0] - T(uv.x())) / T(sigma_px);
    r[1] = (q[1] - T(uv.y())) / T(sigma_px);
    return true;
  }
};

// The same through a second camera rigidly attached to the first: camera b sees the target
// point at T_b_a * T_a_target * X. Parameter blocks: b's intrinsics, T_b_a, T_a_target
// (PoseBlocks). The extrinsics of a camera pair (and of a rig) are solved with it.
template <typename CameraModelT>
struct TargetPointReprojectionThroughPose {
  Eigen::Vector3d X_target;
  Eigen::Vector2d uv;
  double sigma_px = 1.0;

  template <typename T>
  bool operator()(const T* intrinsics, const T* T_b_a, const T* T_a_target, T* r) const {
    const T X[3] = {T(X_target.x()), T(X_target.y()), T(X_target.z())};
    T p_a[3], p_b[3];
    TransformPoint(T_a_target, X, p_a);
    TransformPoint(T_b_a, p_a, p_b);
    T q[2];
    if (!CameraModelT::Project(intrinsics, p_b, q)) return false;
    r[0] = (q[0] - T(uv.x())) / T(sigma_px);
    r[1] = (q[1] - T(uv.y())) / T(sigma_px);
    return true;
  }
};

// Gaussian prior on an N-parameter block: r = W (x - x0), with W^T W the information (inverse
// covariance) of the prior estimate x0, so |r|^2 is its Mahalanobis distance. How a calibrated
// quantity's uncertainty (a camera's intrinsics) enters a later solve.
template <int N>
struct GaussianPrior {
  Eigen::Matrix<double, N, 1> x0;
  Eigen::Matrix<double, N, N> W;

  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < N; ++i) {
      r[i] = T(0);
      for (int j = 0; j < N; ++j) r[i] += T(W(i, j)) * (x[j] - T(x0(j)));
    }
    return true;
  }
};

}  // namespace panoptes::estimation

