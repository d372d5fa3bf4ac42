// A rigid transform as a Ceres parameter block on SE(3): [qx qy qz qw tx ty tz] (Eigen's
// quaternion storage order, then the translation), on the product of Ceres's
// EigenQuaternionManifold and R^3. The tangent is [rotation (3), translation (3)]: the rotation
// increment is applied on the left of the quaternion (q <- exp(dq) * q), the translation added.
// Every calibration of the rig (intrinsics, pairs, camera-IMU, range sensors) stores its poses
// this way.
#pragma once

#include <array>

#include <ceres/manifold.h>
#include <ceres/product_manifold.h>
#include <ceres/rotation.h>

#include "core/geometry/pose.h"

namespace panoptes::estimation {

using PoseManifold = ceres::ProductManifold<ceres::EigenQuaternionManifold, ceres::EuclideanManifold<3>>;

struct PoseBlock {
  static constexpr int kAmbientSize = 7;
  static constexpr int kTangentSize = 6;
  std::array<double, kAmbientSize> v{0, 0, 0, 1, 0, 0, 0};

  double* data() { return v.data(); }
  const double* data() const { return v.data(); }

  static PoseBlock FromPose(const geometry::Pose& T);
  geometry::Pose ToPose() const;
};

// p_out = T * p for a pose block (any scalar, for autodiff).
template <typename T>
void TransformPoint(const T* pose, const T* p, T* out) {
  // Eigen's order is x y z w; ceres::QuaternionRotatePoint wants w x y z.
  const T q_wxyz[4] = {pose[3], pose[0], pose[1], pose[2]};
  ceres::UnitQuaternionRotatePoint(q_wxyz, p, out);
  out[0] += pose[4];
  out[1] += pose[5];
  out[2] += pose[6];
}

}  // namespace panoptes::estimation
