#include "core/estimation/pose_covariance.h"

namespace panoptes::estimation {
namespace {

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

}  // namespace

Matrix6d PoseCovarianceFromCeresTangent(const Matrix6d& tangent) {
  Matrix6d S = Matrix6d::Identity();
  S.topLeftCorner<3, 3>() *= 2;  // w = 2 delta (EigenQuaternionManifold::Plus)
  return S * tangent * S.transpose();
}

Matrix6d InversePoseCovariance(const geometry::Pose& T, const Matrix6d& cov_T) {
  // T^-1 = (R^T, -R^T t). Perturbing T: R^T <- R^T exp(-w) = exp(-R^T w) R^T, and
  // -R^T exp(-w)(t + tau) = -R^T t - R^T [t]x w - R^T tau to first order.
  const Eigen::Matrix3d Rt = T.linear().transpose();
  Matrix6d J = Matrix6d::Zero();
  J.topLeftCorner<3, 3>() = -Rt;
  J.bottomLeftCorner<3, 3>() = -Rt * Skew(T.translation());
  J.bottomRightCorner<3, 3>() = -Rt;
  return J * cov_T * J.transpose();
}

Matrix6d RelativePoseCovariance(const geometry::Pose& A, const Matrix6d& cov_A, const geometry::Pose& B,
                                const Matrix6d& cov_B) {
  // C = A^-1 B: R_C = R_A^T R_B, t_C = R_A^T (t_B - t_A).
  //  from B: w_C = R_A^T w_B, tau_C = R_A^T tau_B;
  //  from A: w_C = -R_A^T w_A, tau_C = R_A^T [t_B - t_A]x w_A - R_A^T tau_A.
  const Eigen::Matrix3d Rt = A.linear().transpose();
  Matrix6d JA = Matrix6d::Zero(), JB = Matrix6d::Zero();
  JA.topLeftCorner<3, 3>() = -Rt;
  JA.bottomLeftCorner<3, 3>() = Rt * Skew(B.translation() - A.translation());
  JA.bottomRightCorner<3, 3>() = -Rt;
  JB.topLeftCorner<3, 3>() = Rt;
  JB.bottomRightCorner<3, 3>() = Rt;
  return JA * cov_A * JA.transpose() + JB * cov_B * JB.transpose();
}

Eigen::Matrix<double, 6, 1> PoseError(const geometry::Pose& estimate, const geometry::Pose& truth) {
  const Eigen::AngleAxisd d(estimate.linear() * truth.linear().transpose());
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = d.angle() * d.axis();
  e.tail<3>() = estimate.translation() - truth.translation();
  return e;
}

}  // namespace panoptes::estimation
