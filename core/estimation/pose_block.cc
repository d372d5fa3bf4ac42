#include "core/estimation/pose_block.h"

namespace panoptes::estimation {

PoseBlock PoseBlock::FromPose(const geometry::Pose& T) {
  PoseBlock b;
  const Eigen::Quaterniond q(T.linear());
  b.v = {q.x(), q.y(), q.z(), q.w(), T.translation().x(), T.translation().y(), T.translation().z()};
  return b;
}

geometry::Pose PoseBlock::ToPose() const {
  geometry::Pose T = geometry::Pose::Identity();
  T.linear() = Eigen::Quaterniond(v[3], v[0], v[1], v[2]).normalized().toRotationMatrix();
  T.translation() = Eigen::Vector3d(v[4], v[5], v[6]);
  return T;
}

}  // namespace panoptes::estimation
