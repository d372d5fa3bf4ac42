// First-order covariance algebra of rigid transforms, in the one parametrisation every
// calibration of the rig reports (docs/conventions.md): a 6x6 covariance of a pose T_a_b over
// [w (rad), tau (m)], where the perturbed pose is R_a_b <- exp(w) R_a_b, t_a_b <- t_a_b + tau.
#pragma once

#include <Eigen/Core>

#include "core/geometry/pose.h"

namespace panoptes::estimation {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// A pose with its covariance in this parametrisation.
struct PoseEstimate {
  geometry::Pose T = geometry::Pose::Identity();
  Matrix6d covariance = Matrix6d::Zero();
  bool covariance_ok = false;
};

// A PoseBlock's tangent covariance as ceres::Covariance returns it (the EigenQuaternion
// manifold's delta is half the rotation vector) -> the [w, tau] parametrisation above.
Matrix6d PoseCovarianceFromCeresTangent(const Matrix6d& tangent);

// Covariance of T^-1 from that of T.
Matrix6d InversePoseCovariance(const geometry::Pose& T, const Matrix6d& cov_T);

// Covariance of A^-1 B from those of A and B, independent (the paper's T12 = T31^-1 T32 through
// the auxiliary camera, docs/method.md 1 step 3).
Matrix6d RelativePoseCovariance(const geometry::Pose& A, const Matrix6d& cov_A, const geometry::Pose& B,
                                const Matrix6d& cov_B);

// The error of an estimate against the truth in the same parametrisation: [w, tau] with
// R_est = exp(w) R_true, t_est = t_true + tau.
Eigen::Matrix<double, 6, 1> PoseError(const geometry::Pose& estimate, const geometry::Pose& truth);

}  // namespace panoptes::estimation
