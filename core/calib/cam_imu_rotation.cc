#include "core/calib/cam_imu_rotation.h"

#include <cmath>
#include <sstream>

#include <Eigen/Dense>

#include "core/common/error.h"
#include "core/geometry/pose.h"

namespace panoptes::calib {
namespace {

constexpr char kSource[] = "camera-imu";
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Eigen::Vector4d Wxyz(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }
Eigen::Quaterniond FromWxyz(const Eigen::Vector4d& v) { return Eigen::Quaterniond(v[0], v[1], v[2], v[3]); }

void CheckUnit(const Eigen::Quaterniond& q, const char* name, size_t n) {
  PANOPTES_INPUT_CHECK(q.coeffs().allFinite() && std::abs(q.norm() - 1) < 1e-6, kSource,
                       "position " << n << ": " << name << " is not a unit quaternion (|q| = " << q.norm() << ")");
}

// Scatter of the per-position estimates about q: rotation vectors of q^-1 q_n (degrees).
CamImuRotationEstimate Score(const Eigen::Quaterniond& q, const std::vector<Eigen::Quaterniond>& qs) {
  CamImuRotationEstimate e;
  e.q_cam_imu = q;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero();
  double total = 0;
  for (const auto& qn : qs) {
    const Eigen::AngleAxisd d(q.conjugate() * qn);
    double angle = d.angle();
    if (angle > M_PI) angle -= 2 * M_PI;  // the shorter way round
    const Eigen::Vector3d w = angle * d.axis() * kRadToDeg;
    sq += w.cwiseAbs2();
    total += w.squaredNorm();
  }
  const double M = double(qs.size());
  e.residual_rms_deg = std::sqrt(total / M);
  if (qs.size() > 1) e.std_deg = (sq / (M * (M - 1))).cwiseSqrt();
  return e;
}

}  // namespace

Eigen::Matrix4d LeftMultiplicationMatrix(const Eigen::Quaterniond& q) {
  const double w = q.w(), x = q.x(), y = q.y(), z = q.z();
  Eigen::Matrix4d L;
  L << w, -x, -y, -z,  //
      x, w, -z, y,     //
      y, z, w, -x,     //
      z, -y, x, w;
  return L;
}

CamImuRotationSummary EstimateCamImuRotation(const std::vector<CamImuObservation>& obs) {
  PANOPTES_INPUT_CHECK(!obs.empty(), kSource, "no target positions");
  CamImuRotationSummary s;
  s.positions = int(obs.size());
  // Eq. (A.1)-(A.4) in our frames, stacked over the positions and solved by eq. (7).
  Eigen::MatrixXd Q(4 * obs.size(), 4);
  Eigen::VectorXd v(4 * obs.size());
  for (size_t n = 0; n < obs.size(); ++n) {
    CheckUnit(obs[n].q_cam_target, "q_cam_target", n);
    CheckUnit(obs[n].q_world_target, "q_world_target", n);
    CheckUnit(obs[n].q_world_imu, "q_world_imu", n);
    const Eigen::Quaterniond& q_world_imu = obs[n].q_world_imu;
    const Eigen::Quaterniond& q_cam_target = obs[n].q_cam_target;
    const Eigen::Quaterniond& q_world_target = obs[n].q_world_target;
    // q_world_imu = q_world_target q_target_cam q_cam_imu  =>  L(q_world_target q_target_cam) v = q_world_imu
    // (eq. A.2 with its Q of eq. 9), v = q_cam_imu.
    const Eigen::Quaterniond a = q_world_target * q_cam_target.conjugate();
    Q.middleRows(4 * n, 4) = LeftMultiplicationMatrix(a);
    v.segment(4 * n, 4) = Wxyz(q_world_imu);
    s.per_position.push_back(a.conjugate() * q_world_imu);
  }
  // The paper's eq. (7), literally; eq. (8) needs a unit quaternion, so it is normalised there.
  const Eigen::Vector4d paper = (Q.transpose() * Q).ldlt().solve(Q.transpose() * v);
  if (paper.norm() < 0.5) {
    std::ostringstream os;
    os << "the paper's least squares (eq. 7) averages quaternions of opposite signs: |v| = " << paper.norm()
       << " of 1, its rotation is meaningless";
    s.message = os.str();
  }
  s.paper = Score(FromWxyz(paper.norm() > 0 ? Eigen::Vector4d(paper.normalized()) : Eigen::Vector4d(1, 0, 0, 0)),
                  s.per_position);
  // Sign-aligned: every q_n into the hemisphere of the first.
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  const Eigen::Vector4d ref = Wxyz(s.per_position[0]);
  for (const auto& q : s.per_position) {
    const Eigen::Vector4d w = Wxyz(q);
    sum += w.dot(ref) < 0 ? Eigen::Vector4d(-w) : w;
  }
  s.sign_aligned = Score(FromWxyz(sum.normalized()), s.per_position);
  // Optimal (Markley, Cheng, Crassidis, Oshman 2007): dominant eigenvector of sum q q^T.
  s.optimal = Score(geometry::AverageRotation(s.per_position), s.per_position);
  return s;
}

}  // namespace panoptes::calib
