// Rotation between the reference camera and the IMU in its housing (docs/method.md 5, section 4.1 and
// appendix A): the target is set to M known angular positions; at each the calibration gives the
// camera's pose to the target and the IMU its attitude, so
//   R_world_imu,n = R_world_target,n R_target_cam,n R_cam_imu          (eq. 5 in our frames)
// and every position gives one estimate q_n of q_cam_imu = q_cam_target,n q_target_world,n
// q_world_imu,n (eq. 6, A.1). Three estimators of their mean:
//  - the paper's: eq. (7) least squares of the stacked (A.4) Q v = v with Q of eq. (9); since Q
//    is orthogonal it is the plain average of the q_n — no sign alignment (q and -q are one
//    rotation), normalised only for eq. (8);
//  - sign-aligned: each q_n turned into the hemisphere of the first, averaged, normalised;
//  - optimal: Markley's average, the dominant eigenvector of sum q_n q_n^T (sign-invariant; the
//    maximum-likelihood rotation for isotropic noise on the q_n).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace panoptes::calib {

// Unit quaternions (Hamilton, Eigen) as their sources deliver them: the sign of each is
// arbitrary (an attitude filter's output may flip between positions).
struct CamImuObservation {
  Eigen::Quaterniond q_cam_target;    // from the camera's calibration at this position
  Eigen::Quaterniond q_world_target;  // the target's known angular position
  Eigen::Quaterniond q_world_imu;     // the IMU's attitude there (eq. 4 / the attitude filter)
};

struct CamImuRotationEstimate {
  Eigen::Quaterniond q_cam_imu = Eigen::Quaterniond::Identity();
  double residual_rms_deg = 0;  // RMS angle between the per-position estimates and this one
  // Standard deviation of the estimate, per axis of its rotation vector (q^-1 q_n, degrees):
  // the scatter of the positions, sqrt(sum d_n^2 / (M (M - 1))) (0 for M = 1), in quadrature
  // with the levelling's common-mode part (AddLevellingUncertainty), which no number of
  // positions averages out.
  Eigen::Vector3d std_deg = Eigen::Vector3d::Zero();
  Eigen::Vector3d scatter_std_deg = Eigen::Vector3d::Zero(), levelling_std_deg = Eigen::Vector3d::Zero();
};

struct CamImuRotationSummary {
  int positions = 0;
  std::vector<Eigen::Quaterniond> per_position;  // q_n, as computed (signs as they come)
  CamImuRotationEstimate paper, sign_aligned, optimal;
  std::string message;  // e.g. the paper's average cancelling out
};

// Throws InputError("camera-imu") for no positions or a quaternion that is not of unit norm.
CamImuRotationSummary EstimateCamImuRotation(const std::vector<CamImuObservation>& observations);

// The levelling's uncertainty (eq. 4 from a calibrated accelerometer) is common to every
// position: an accelerometer calibration off by d tilts every q_world_imu alike. `observe(d)`
// gives the observations with the calibration moved by d; `covariance` is the calibration's
// (its parameters' order). Propagated by central differences along the covariance's principal
// axes (exact to first order) into each estimator's levelling_std_deg and std_deg.
void AddLevellingUncertainty(CamImuRotationSummary* summary,
                             const std::function<std::vector<CamImuObservation>(const Eigen::VectorXd&)>& observe,
                             const Eigen::MatrixXd& covariance);

// The paper's eq. (9): the 4x4 matrix of left multiplication by q, L(q) v = q . v, in the
// [w x y z] order of the paper's vectors.
Eigen::Matrix4d LeftMultiplicationMatrix(const Eigen::Quaterniond& q);

}  // namespace panoptes::calib
