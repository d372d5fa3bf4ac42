#include "core/geometry/pose.h"

#include <Eigen/Eigenvalues>

#include <cmath>

#include "core/common/error.h"

namespace panoptes::geometry {

Pose PoseFromRowMajor(const std::vector<double>& m, const std::string& source) {
  PANOPTES_INPUT_CHECK(m.size() == 16, source,
                       "expected 16 numbers of a row-major 4x4 matrix, got " << m.size());
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      const double v = m[4 * r + c];
      PANOPTES_INPUT_CHECK(std::isfinite(v), source, "element (" << r << "," << c << ") is not finite");
      M(r, c) = v;
    }
  PANOPTES_INPUT_CHECK(M.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1), 1e-9), source,
                       "last row must be [0 0 0 1]");
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const double orth = (R.transpose() * R - Eigen::Matrix3d::Identity()).norm();
  PANOPTES_INPUT_CHECK(orth < 1e-6 && R.determinant() > 0, source,
                       "rotation block is not a proper rotation (|R^T R - I| = " << orth
                                                                               << ", det = "
                                                                               << R.determinant()
                                                                               << ")");
  Pose T = Pose::Identity();
  T.linear() = R;
  T.translation() = M.topRightCorner<3, 1>();
  return T;
}

std::vector<double> PoseToRowMajor(const Pose& T) {
  std::vector<double> m(16);
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) m[4 * r + c] = M(r, c);
  return m;
}

Eigen::Matrix3d Rz(double phi) {
  return Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

Eigen::Matrix3d Rx(double theta) {
  return Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

Eigen::Matrix3d RotationFromVector(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  return angle > 0 ? Eigen::AngleAxisd(angle, r / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
}

double RotationAngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  return Eigen::AngleAxisd(R_a.transpose() * R_b).angle();
}

Pose LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, const Eigen::Vector3d& down) {
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = down.cross(z);
  PANOPTES_CHECK(x.norm() > 1e-9);
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Pose T = Pose::Identity();
  T.linear().col(0) = x;
  T.linear().col(1) = y;
  T.linear().col(2) = z;
  T.translation() = eye;
  return T;
}

Eigen::Quaterniond AverageRotation(const std::vector<Eigen::Quaterniond>& q) {
  PANOPTES_CHECK(!q.empty());
  Eigen::Matrix4d S = Eigen::Matrix4d::Zero();
  for (const auto& r : q) S += r.coeffs() * r.coeffs().transpose();  // Eigen's [x y z w]
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> eig(S);
  const Eigen::Vector4d v = eig.eigenvectors().col(3);
  return Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized();
}

}  // namespace panoptes::geometry

